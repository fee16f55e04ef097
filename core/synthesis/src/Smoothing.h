#pragma once
// The 1-2-1 smoothing of the opening trajectories (unit selection's context means and its
// acoustic target), inside the synthesis library.

#include <cmath>
#include <vector>

namespace thead::core::detail {

/// out[t] = (raw[t-1] + 2 raw[t] + raw[t+1]) / 4 over the finite neighbours within range (NaN
/// where none is finite). out must hold raw.size() values.
inline void smooth121(const std::vector<float>& raw, std::vector<float>& out) {
  const int n = static_cast<int>(raw.size());
  for (int t = 0; t < n; ++t) {
    float sum = 0, w = 0;
    for (int d = -1; d <= 1; ++d) {
      const int u = t + d;
      if (u < 0 || u >= n || !std::isfinite(raw[u])) continue;
      const float c = d == 0 ? 2.f : 1.f;
      sum += c * raw[u], w += c;
    }
    out[t] = w > 0 ? sum / w : NAN;
  }
}

}  // namespace thead::core::detail
