#pragma once
// Time value types. All times in the project are thead::core::Seconds (a std::chrono duration
// of double seconds) measured from the start of a recording; never loose doubles.

#include <chrono>
#include <cmath>
#include <cstdint>

namespace thead::core {

/// A time or a duration in seconds.
using Seconds = std::chrono::duration<double>;

/// A half-open time range [begin, end) in seconds. begin <= end for a valid range.
struct TimeRange {
  Seconds begin{0.0};
  Seconds end{0.0};

  constexpr Seconds duration() const { return end - begin; }
  constexpr bool valid() const { return begin <= end; }
  constexpr bool contains(Seconds t) const { return begin <= t && t < end; }
  constexpr Seconds center() const { return (begin + end) / 2.0; }
  friend constexpr bool operator==(const TimeRange&, const TimeRange&) = default;
};

/// Converts a count of units of a fixed rate (samples at 16 kHz, GRID's 1/25000 s) to seconds.
constexpr Seconds fromUnits(int64_t units, double unitsPerSecond) {
  return Seconds(static_cast<double>(units) / unitsPerSecond);
}

/// Converts seconds to the nearest whole count of units of a fixed rate.
inline int64_t toUnits(Seconds t, double unitsPerSecond) {
  return static_cast<int64_t>(std::llround(t.count() * unitsPerSecond));
}

}  // namespace thead::core
