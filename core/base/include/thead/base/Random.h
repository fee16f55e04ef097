#pragma once
// A small, portable random generator (splitmix64): the same numbers on every platform and
// standard library, for seeded, reproducible work (the virtual talent, studies).

#include <cstdint>

namespace thead::core {

class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}
  uint64_t next();
  double uniform();                      ///< [0, 1)
  double uniform(double lo, double hi);  ///< [lo, hi)
  double normal();                       ///< standard normal (Box-Muller)

 private:
  uint64_t state_;
};

}  // namespace thead::core
