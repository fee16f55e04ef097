#pragma once
// Number formatting shared by the preview window's files.
#include <QString>
#include <cmath>

namespace thead::app {

/// v with `decimals` decimals, "-" for NaN or infinity.
inline QString num(double v, int decimals = 2) { return std::isfinite(v) ? QString::number(v, 'f', decimals) : "-"; }

}  // namespace thead::app
