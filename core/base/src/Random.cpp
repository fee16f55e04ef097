#include "thead/base/Random.h"

#include <algorithm>
#include <cmath>

namespace thead::core {

uint64_t SplitMix64::next() {
  uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double SplitMix64::uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
double SplitMix64::uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
double SplitMix64::normal() {
  double u1 = std::max(1e-300, uniform()), u2 = uniform();
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * 3.14159265358979323846 * u2);
}

}  // namespace thead::core
