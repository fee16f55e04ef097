#pragma once
#include <gtest/gtest.h>

#include "thead/labels/LabelFormat.h"
#include "thead/labels/LabelTimeline.h"

namespace thead::test {

/// Times in the line formats are written with 6 decimals (thesis, Audacity): 1 microsecond.
inline constexpr double kSixDecimalTolerance = 0.5e-6;

/// A timeline with phone, word and point tiers, non-ASCII and quote characters in labels.
inline core::LabelTimeline sampleTimeline() {
  using core::Seconds;
  core::LabelTimeline tl;
  tl.extent = {Seconds(0.0), Seconds(1.5)};
  core::Tier phones = core::Tier::intervalTier("phones");
  phones.intervals = {{{Seconds(0.1), Seconds(0.25)}, "b"},
                      {{Seconds(0.25), Seconds(0.4)}, "ao"},
                      {{Seconds(0.4), Seconds(0.55)}, "y"},
                      {{Seconds(0.7), Seconds(0.9)}, "z"},
                      {{Seconds(0.9), Seconds(1.2)}, "uw"}};
  core::Tier words = core::Tier::intervalTier("words");
  words.intervals = {{{Seconds(0.1), Seconds(0.55)}, "boy"}, {{Seconds(0.7), Seconds(1.2)}, "Z\xC3\xBCrich \"zoo\""}};
  core::Tier tones = core::Tier::pointTier("tones");
  tones.points = {{Seconds(0.3), "H*"}, {Seconds(1.2), "L-L%"}};
  tl.tiers = {phones, words, tones};
  return tl;
}

inline void expectSameIntervals(const core::Tier& a, const core::Tier& b, double tol) {
  ASSERT_EQ(a.intervals.size(), b.intervals.size()) << a.name;
  for (size_t i = 0; i < a.intervals.size(); ++i) {
    EXPECT_EQ(a.intervals[i].text, b.intervals[i].text) << a.name << " " << i;
    EXPECT_NEAR(a.intervals[i].range.begin.count(), b.intervals[i].range.begin.count(), tol) << a.name << " " << i;
    EXPECT_NEAR(a.intervals[i].range.end.count(), b.intervals[i].range.end.count(), tol) << a.name << " " << i;
  }
}

/// Readable names for tests parameterized by (format, encoding).
inline std::string formatEncodingName(
    const ::testing::TestParamInfo<std::tuple<core::LabelFormat, core::TextEncoding>>& info) {
  static const char* enc[] = {"utf8", "utf8bom", "utf16le", "utf16be"};
  std::string f(core::formatName(std::get<0>(info.param)));
  for (char& c : f)
    if (c == '-') c = '_';
  return f + "_" + enc[static_cast<int>(std::get<1>(info.param))];
}

}  // namespace thead::test
