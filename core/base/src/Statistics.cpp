#include "thead/base/Statistics.h"

#include <algorithm>
#include <cmath>

namespace thead::core {

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  int n = 0;
  for (size_t t = 0; t < std::min(a.size(), b.size()); ++t) {
    const double x = a[t], y = b[t];
    if (!std::isfinite(x) || !std::isfinite(y)) continue;
    sx += x, sy += y, sxx += x * x, syy += y * y, sxy += x * y, ++n;
  }
  if (n < 2) return NAN;
  const double vx = sxx - sx * sx / n, vy = syy - sy * sy / n;
  return vx > 1e-12 && vy > 1e-12 ? (sxy - sx * sy / n) / std::sqrt(vx * vy) : NAN;
}

double finiteMean(const std::vector<double>& v) {
  double s = 0;
  int n = 0;
  for (double x : v)
    if (std::isfinite(x)) s += x, ++n;
  return n ? s / n : NAN;
}

double finiteStandardDeviation(const std::vector<double>& v) {
  double s = 0, s2 = 0;
  int n = 0;
  for (double x : v)
    if (std::isfinite(x)) s += x, s2 += x * x, ++n;
  return n > 1 ? std::sqrt(std::max(0.0, (s2 - s * s / n) / (n - 1))) : NAN;
}

}  // namespace thead::core
