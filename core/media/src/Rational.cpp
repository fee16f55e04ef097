#include "thead/media/Rational.h"

#include <cmath>

namespace thead::core {

std::string Rational::toString() const {
  if (den == 1) return std::to_string(num);
  return std::to_string(num) + "/" + std::to_string(den);
}

int64_t FrameRate::frameAt(Seconds t) const { return static_cast<int64_t>(std::floor(t.count() * perSecond() + 1e-6)); }

}  // namespace thead::core
