#pragma once
// Exact rational numbers for frame rates and time bases (25/1, 30000/1001).

#include <cmath>
#include <cstdint>
#include <string>

#include "thead/base/Time.h"

namespace thead::core {

struct Rational {
  int64_t num = 0;
  int64_t den = 1;

  constexpr double toDouble() const { return den == 0 ? 0.0 : static_cast<double>(num) / static_cast<double>(den); }
  constexpr bool valid() const { return num > 0 && den > 0; }
  /// "25" or "30000/1001".
  std::string toString() const;
  friend constexpr bool operator==(const Rational&, const Rational&) = default;
};

/// A frame rate in frames per second.
struct FrameRate {
  Rational fps{25, 1};

  constexpr double perSecond() const { return fps.toDouble(); }
  /// The rate of `perSecond` frames a second: exact when whole (25/1), else to a thousandth (29970/1000).
  static FrameRate fromPerSecond(double perSecond) {
    const bool whole = std::abs(perSecond - std::round(perSecond)) < 1e-9;
    return whole ? FrameRate{Rational{static_cast<int64_t>(std::lround(perSecond)), 1}}
                 : FrameRate{Rational{static_cast<int64_t>(std::lround(perSecond * 1000)), 1000}};
  }
  /// Time of frame n from frame 0.
  Seconds timeOf(int64_t frame) const {
    return Seconds(static_cast<double>(frame) * static_cast<double>(fps.den) / static_cast<double>(fps.num));
  }
  /// The frame showing at time t (frame 0 at t = 0).
  int64_t frameAt(Seconds t) const;
  friend constexpr bool operator==(const FrameRate&, const FrameRate&) = default;
};

}  // namespace thead::core
