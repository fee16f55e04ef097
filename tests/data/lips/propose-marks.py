#!/usr/bin/env python3
"""Proposes the lip marks of one frame by the written rules of README.md ("GRID's other speakers");
the person marking checks each on an enlargement and corrects it where the rule is fooled.

usage: propose-marks.py IMAGE SENTENCE FRAME LINE_ROW X_FROM X_TO closed|open
  IMAGE     the frame, decoded as the fixture's were: ffmpeg -i CLIP -vsync 0 f%03d.png (frame N is
            file N+1; thead frame's chroma filter differs, which moves a mark by up to half a pixel)
  LINE_ROW  the row of the line between the lips near the middle, read off the enlargement
  X_FROM, X_TO  columns to scan, a few pixels beyond each mouth corner
Prints a line of grid-other-speakers-lips.tsv. Needs Python 3 with numpy and Pillow.
"""
import sys
from PIL import Image
import numpy as np
path = sys.argv[1]
s, f, cy, xa, xb, state = sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5]), int(sys.argv[6]), sys.argv[7]
im = np.asarray(Image.open(path).convert('RGB')).astype(float)
L = im @ np.array([0.299, 0.587, 0.114])
red = (im[..., 0] - im[..., 1]) / np.maximum(im[..., 0], 1)
xs = np.arange(xa, xb + 1)
depth = np.array([(L[cy - 9, x] + L[cy + 9, x]) / 2 - L[cy - 3:cy + 4, x].min() for x in xs])
rowOf = {x: cy - 3 + int(np.argmin(L[cy - 3:cy + 4, x])) for x in xs}
mid = len(xs) // 2
def corner(step):
    # from the outside (skin) inward: the first column where the line's depth reaches half of the
    # depth 3-8 columns further in (the line's end, at half its contrast)
    i = 0 if step > 0 else len(xs) - 1
    core = np.median(depth[len(xs) // 4: 3 * len(xs) // 4])
    while 0 <= i + step < len(xs):
        j = i + step
        inner = [depth[j + step * k] for k in range(3, 9) if 0 <= j + step * k < len(xs)]
        P = np.median(inner)
        if P > 0.6 * core and depth[j] >= 0.5 * P:
            t = (0.5 * P - depth[i]) / max(depth[j] - depth[i], 1e-6)
            return xs[i] + step * t, rowOf[xs[j]]
        i = j
    return None
(xr, yr), (xl, yl) = corner(+1), corner(-1)
mx = (xr + xl) / 2
def colv(a, y):  # 3-column mean at the midline, linear in x
    x0 = int(np.floor(mx)); t = mx - x0
    v = lambda xx: a[y, xx - 1:xx + 2].mean()
    return (1 - t) * v(x0) + t * v(x0 + 1)
Rr = {y: colv(red, y) for y in range(cy - 20, cy + 22)}
Lc = {y: colv(L, y) for y in range(cy - 20, cy + 22)}
# lip-likeness: the lip's redness, damped where a row is darker than 0.75 of the lips (a dark cavity is not lip however red)
yr0 = max(range(cy - 8, cy + 9), key=lambda y: Rr[y]); Llip = max(Lc[y] for y in range(cy - 8, cy + 9) if Rr[y] > 0.8 * Rr[yr0])
R = {y: Rr[y] * min(1.0, Lc[y] / (0.75 * Llip)) for y in Rr}
def crossing(ys, level):  # first crossing of level walking along ys (from above the level to below it)
    for a, b in zip(ys, ys[1:]):
        if (R[a] - level) * (R[b] - level) <= 0 and R[a] != R[b]:
            return a + (b - a) * (R[a] - level) / (R[a] - R[b])
    return float('nan')
skinUp = np.mean([R[y] for y in range(cy - 16, cy - 12)])
skinDn = np.mean([R[y] for y in range(cy + 16, cy + 20)])
upRows = range(cy - 12, cy + 1); dnRows = range(cy, cy + 15)
lipUp = max(R[y] for y in upRows); yUp = max(upRows, key=lambda y: R[y])
lipDn = max(R[y] for y in dnRows); yDn = max(dnRows, key=lambda y: R[y])
uo = crossing(list(range(cy - 14, yUp + 1)), (skinUp + lipUp) / 2)
lo = crossing(list(range(cy + 18, yDn - 1, -1)), (skinDn + lipDn) / 2)
if state == 'closed':
    # the line's centre: luminance-weighted darkness over its rows at the midline
    ys = range(cy - 3, cy + 4)
    Lm = {y: colv(L, y) for y in ys}
    ref = max(Lm.values()); w = {y: max(0, ref - Lm[y] - 0.5 * (ref - min(Lm.values()))) for y in ys}
    ui = li = sum(y * w[y] for y in ys) / sum(w.values())
else:
    gapRows = [y for y in range(yUp, yDn + 1)]
    yg = min(gapRows, key=lambda y: R[y]); gap = R[yg]
    ui = crossing(list(range(yUp, yg + 1)), (lipUp + gap) / 2)
    li = crossing(list(range(yDn, yg - 1, -1)), (lipDn + gap) / 2)
print(f'{s}\t{f}\t{state}\t{xr:.1f}\t{yr:.1f}\t{xl:.1f}\t{yl:.1f}\t{mx:.1f}\t{uo:.1f}\t{ui:.1f}\t{li:.1f}\t{lo:.1f}')
