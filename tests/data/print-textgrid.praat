# Reads a TextGrid with Praat and prints its tiers, one item a line:
#   tiers N
#   tier NAME interval|point COUNT
#   START END TEXT        (intervals, times with 6 decimals; empty intervals included)
#   TIME MARK             (points)
form Print TextGrid
  sentence path
endform
tg = Read from file: path$
n = Get number of tiers
writeInfoLine: "tiers ", n
for i to n
  selectObject: tg
  name$ = Get tier name: i
  isInterval = Is interval tier: i
  if isInterval
    k = Get number of intervals: i
    appendInfoLine: "tier ", name$, " interval ", k
    for j to k
      t0 = Get start time of interval: i, j
      t1 = Get end time of interval: i, j
      label$ = Get label of interval: i, j
      appendInfoLine: fixed$(t0, 6), " ", fixed$(t1, 6), " ", label$
    endfor
  else
    k = Get number of points: i
    appendInfoLine: "tier ", name$, " point ", k
    for j to k
      t = Get time of point: i, j
      label$ = Get label of point: i, j
      appendInfoLine: fixed$(t, 6), " ", label$
    endfor
  endif
endfor
