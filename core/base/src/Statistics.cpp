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

}  // namespace thead::core
