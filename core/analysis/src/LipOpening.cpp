// The inner lip opening down the midline (thesis §2.6.2, the inner lip contour), measured as an
// eye judges a low-resolution mouth: the lips meet (a line, darker than the lips but not as dark
// as the cavity) or there is a dark gap or teeth between them.
#include "LipOpening.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace thead::core::detail {

namespace {

/// The value at quantile q of v, interpolated between ranks; 0 for none.
double interpolatedQuantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(pos));
  const size_t j = std::min(v.size() - 1, i + 1);
  return v[i] + (pos - static_cast<double>(i)) * (v[j] - v[i]);
}

/// The midline's rows: mean colour of three columns, its luminance (HSL) and redness 1 - G/R.
struct Profile {
  int y0 = 0;
  std::vector<double> lum, red;
  int size() const { return static_cast<int>(lum.size()); }
};

Profile midlineProfile(const cv::Mat& bgr, int cx, double axis, double width) {
  Profile p;
  p.y0 = std::clamp(static_cast<int>(std::floor(axis - 0.4 * width)), 0, bgr.rows - 1);
  const int y1 = std::clamp(static_cast<int>(std::ceil(axis + 0.4 * width)), 0, bgr.rows - 1);
  for (int y = p.y0; y <= y1; ++y) {
    double b = 0, g = 0, r = 0;
    for (int dx = -1; dx <= 1; ++dx) {
      const cv::Vec3b& c = bgr.at<cv::Vec3b>(y, std::clamp(cx + dx, 0, bgr.cols - 1));
      b += c[0] / 3.0, g += c[1] / 3.0, r += c[2] / 3.0;
    }
    p.lum.push_back(0.5 * (std::max({b, g, r}) + std::min({b, g, r})));
    p.red.push_back((r - g) / std::max(r, 1.0));
  }
  return p;
}

}  // namespace

LipOpening measureLipOpening(const cv::Mat& bgr, int cx, double axis, double width, const LipOpeningOptions& o) {
  LipOpening out;
  if (bgr.empty() || !(width > 2)) return out;
  const Profile p = midlineProfile(bgr, cx, axis, width);
  const int n = p.size();
  if (n < 5) return out;
  const auto& L = p.lum;
  const auto& red = p.red;
  auto near = [&](int k) { return std::abs(p.y0 + k - axis) < 0.3 * width; };
  // The lips: the reddest rows near the axis.
  std::vector<double> nearRed;
  for (int k = 0; k < n; ++k)
    if (near(k)) nearRed.push_back(red[k]);
  if (nearRed.size() < 3) return out;
  const double lipRed = interpolatedQuantile(nearRed, 0.8);
  std::vector<char> lip(n);
  std::vector<double> lipLum;
  for (int k = 0; k < n; ++k)
    if ((lip[k] = near(k) && red[k] >= lipRed - 0.06)) lipLum.push_back(L[k]);
  if (lipLum.empty()) return out;
  // A red row much darker than the lips is the cavity (a tongue in the shadow), not lip.
  {
    const double bright = interpolatedQuantile(lipLum, 0.8);
    lipLum.clear();
    for (int k = 0; k < n; ++k)
      if (lip[k] && (lip[k] = L[k] >= o.cavityFraction * bright)) lipLum.push_back(L[k]);
    if (lipLum.empty()) return out;
  }
  const double L0 = interpolatedQuantile(lipLum, 0.5);
  // Teeth (or the cavity's brown shadow) only between an upper and a lower lip row.
  int firstLip = n, lastLip = -1;
  for (int k = 0; k < n; ++k)
    if (lip[k]) firstLip = std::min(firstLip, k), lastLip = k;
  std::vector<char> teeth(n);
  for (int k = firstLip + 1; k < lastLip; ++k) {
    const bool pale = red[k] < lipRed - o.teethRedness;
    const bool shadow = red[k] < lipRed - 0.5 * o.teethRedness && L[k] < o.shadowFraction * L0;
    teeth[k] = (pale || shadow) && L[k] > 0.45 * L0;
  }
  out.valid = true;
  // The run of opening rows through k0: darker than its side's level, or teeth.
  auto run = [&](double thrUpper, double thrLower, int k0, int& a, int& b) {
    a = b = k0;
    while (a - 1 >= 0 && near(a - 1) && (L[a - 1] < thrUpper || teeth[a - 1])) --a;
    while (b + 1 < n && near(b + 1) && (L[b + 1] < thrLower || teeth[b + 1])) ++b;
  };
  const int c = std::clamp(static_cast<int>(std::lround(axis - p.y0)), 0, n - 1);
  const int reach = std::max(2, static_cast<int>(0.15 * width));
  int darkest = c, firstTeeth = -1;
  for (int k = std::max(0, c - reach); k <= std::min(n - 1, c + reach); ++k) {
    if (L[k] < L[darkest]) darkest = k;
    if (teeth[k] && firstTeeth < 0) firstTeeth = k;
  }
  auto closedAt = [&](int k) {
    out.upper = out.lower = p.y0 + k;
    out.openingPx = 0;
    out.runBegin = out.runEnd = p.y0 + k;
    return out;
  };
  double level = o.darkFraction * L0;
  if (L[darkest] >= level && firstTeeth < 0) return closedAt(darkest);
  // Each edge against the lip beside it (2-4 rows beyond the run: past the blurred edge row),
  // twice, as the run settles; false where the run does not hold (the lips meet).
  int k0 = 0, a = 0, b = 0;
  double thrUpper = level, thrLower = level;
  auto settle = [&](int start) {
    k0 = a = b = start;
    run(level, level, k0, a, b);
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<double> up, down;
      for (int k = a - 4; k <= a - 2; ++k)
        if (k >= 0 && k < n) up.push_back(L[k]);
      for (int k = b + 2; k <= b + 4; ++k)
        if (k >= 0 && k < n) down.push_back(L[k]);
      thrUpper = o.darkFraction * (up.empty() ? L0 : interpolatedQuantile(up, 0.5));
      thrLower = o.darkFraction * (down.empty() ? L0 : interpolatedQuantile(down, 0.5));
      int seed = -1;
      bool seedTeeth = false;
      for (int k = a; k <= b; ++k) {
        if (teeth[k]) {
          if (!seedTeeth) seed = k, seedTeeth = true;
        } else if (!seedTeeth && L[k] < std::min(thrUpper, thrLower) && (seed < 0 || L[k] < L[seed])) {
          seed = k;
        }
      }
      if (seed < 0) return false;
      k0 = seed;
      run(thrUpper, thrLower, k0, a, b);
    }
    return true;
  };
  // From the darkest row; where that is only the line where the lips meet but teeth show beside
  // it (a row or two away, the lower teeth under a closed-looking line), from the teeth.
  const int start = L[darkest] < level ? darkest : firstTeeth;
  if (!settle(start)) {
    const int line = k0;  // where the first try settled: the line where the lips meet
    if (!(firstTeeth >= 0 && firstTeeth != start && settle(firstTeeth))) return closedAt(line);
  }
  // The edges at half-way between the lip beside and the cavity's darkest where that is darker
  // still (a deep, sharp cavity: the rendered talent), else at the level that found the run.
  double darkestLum = L0;
  for (int k = a; k <= b; ++k)
    if (!teeth[k]) darkestLum = std::min(darkestLum, L[k]);
  thrUpper = std::min(thrUpper, 0.5 * (thrUpper / o.darkFraction + darkestLum));
  thrLower = std::min(thrLower, 0.5 * (thrLower / o.darkFraction + darkestLum));
  // Sub-pixel edges: where the luminance crosses the level between the run's end row and the
  // lip row beyond (linear between row centres); half a row past the end of a run of teeth.
  auto crossing = [&](int in, int outRow, double thr) {
    if (outRow < 0 || outRow >= n || teeth[in] || !(L[outRow] > L[in])) return 0.5;
    return std::clamp((thr - L[in]) / (L[outRow] - L[in]), 0.0, 1.0);
  };
  out.upper = p.y0 + a - crossing(a, a - 1, thrUpper);
  out.lower = p.y0 + b + crossing(b, b + 1, thrLower);
  out.openingPx = std::max(0.0, out.lower - out.upper);
  out.runBegin = p.y0 + a, out.runEnd = p.y0 + b;
  return out;
}

double lipOuterEdge(const std::vector<double>& red, int from, int last, int step, const LipHighlight& highlight) {
  const int n = static_cast<int>(red.size());
  if (step != 1 && step != -1) return NAN;
  auto inside = [&](int k) { return k >= 0 && k < n; };
  if (!inside(from) || !inside(last) || (last - from) * step < 0) return NAN;
  int reddest = from;
  for (int k = from; k != last + step; k += step)
    if (red[k] > red[reddest]) reddest = k;
  // The skin: the least red tenth of the rows from 3 past the reddest to 5 past the reach or 10
  // past the reddest, whichever is farther (the reach can stop inside a lip in shadow or under
  // a highlight, or run on into skin of a similar hue).
  int far = step > 0 ? std::max(last + 5, reddest + 10) : std::min(last - 5, reddest - 10);
  while (!inside(far)) far -= step;
  std::vector<double> skin;
  for (int k = reddest + 3 * step; (far - k) * step >= 0; k += step) skin.push_back(red[k]);
  if (skin.size() < 2) return NAN;
  const double skinRed = interpolatedQuantile(skin, 0.1);
  if (!(red[reddest] - skinRed > 0.02)) return NAN;
  // A highlight: a row of the lip colour lighter than the lips and than the skin beyond them.
  std::vector<char> bright(n);
  if (highlight.lum.size() == red.size() && highlight.lipColour.size() == red.size()) {
    const double red25 = interpolatedQuantile(skin, 0.25);
    std::vector<double> skinLum;
    for (int k = reddest + 3 * step; (far - k) * step >= 0; k += step)
      if (red[k] <= red25) skinLum.push_back(highlight.lum[k]);
    const double lighter = std::max(highlight.lipLum, interpolatedQuantile(skinLum, 0.5)) + highlight.marginLum;
    for (int k = 0; k < n; ++k) bright[k] = highlight.lipColour[k] && highlight.lum[k] > lighter;
  }
  // From the skin inwards: the lip's outermost border, whatever the lip does inside it.
  const double level = 0.5 * (red[reddest] + skinRed);
  auto lit = [&](int k) { return bright[k] != 0; };
  if (red[far] >= level || lit(far)) return NAN;
  for (int k = far; k != reddest; k -= step) {
    const int in = k - step;
    if (lit(in)) return in + 0.5 * step;  // a highlight on the lip: the border at the row's edge
    if (red[in] >= level) return in + step * std::clamp((red[in] - level) / std::max(red[in] - red[k], 1e-9), 0.0, 1.0);
  }
  return NAN;
}

cv::Point2d lipLineEnd(const cv::Mat& bgr, cv::Point2d corner, double centreX, double width, double maxShare,
                       double minDepth) {
  if (bgr.empty() || !(width > 4) || !std::isfinite(corner.x) || !std::isfinite(corner.y)) return corner;
  const int step = corner.x < centreX ? -1 : 1;  // outwards
  auto lum = [&](int x, int y) {
    const cv::Vec3b& c = bgr.at<cv::Vec3b>(std::clamp(y, 0, bgr.rows - 1), std::clamp(x, 0, bgr.cols - 1));
    return 0.5 * (std::max({c[0], c[1], c[2]}) + std::min({c[0], c[1], c[2]}));
  };
  auto depth = [&](int x, int y) { return 0.5 * (lum(x, y - 5) + lum(x, y + 5)) - lum(x, y); };
  auto darkestNear = [&](int x, int y, int reach) {
    int best = y;
    for (int r = y - reach; r <= y + reach; ++r)
      if (lum(x, r) < lum(x, best)) best = r;
    return best;
  };
  const int x0 = static_cast<int>(std::lround(corner.x));
  const int y0 = darkestNear(x0, static_cast<int>(std::lround(corner.y)), 3);
  // The line's depth just inside the start.
  std::vector<double> inside;
  for (int k = 1, y = y0; k <= 8; ++k) {
    const int x = x0 - step * k;
    y = darkestNear(x, y, 1);
    if (k >= 3) inside.push_back(depth(x, y));
  }
  const double ref = interpolatedQuantile(inside, 0.5);
  if (!(ref >= minDepth)) return corner;
  const double half = 0.5 * ref;
  const int maxSteps = std::max(2, static_cast<int>(maxShare * width));
  int x = x0, y = y0;
  double d = depth(x, y);
  if (d >= half) {  // outwards to where the line fades
    for (int k = 0; k < maxSteps; ++k) {
      const int ny = darkestNear(x + step, y, 1);
      const double nd = depth(x + step, ny);
      if (nd < half)
        return {x + step * std::clamp((d - half) / std::max(d - nd, 1e-9), 0.0, 1.0), static_cast<double>(y)};
      x += step, y = ny, d = nd;
    }
    return {static_cast<double>(x), static_cast<double>(y)};
  }
  for (int k = 0; k < maxSteps; ++k) {  // the colour reached past the line's end: inwards to it
    const int ny = darkestNear(x - step, y, 1);
    const double nd = depth(x - step, ny);
    if (nd >= half)
      return {x - step + step * std::clamp((nd - half) / std::max(nd - d, 1e-9), 0.0, 1.0), static_cast<double>(ny)};
    x -= step, y = ny, d = nd;
  }
  return corner;
}

}  // namespace thead::core::detail
