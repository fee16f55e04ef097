// Praat itself reads the TextGrids we write (long and short, UTF-8 and UTF-16) and sees the
// same tiers, intervals, points and labels.
#include <cstdio>

#include <gtest/gtest.h>

#include "LabelTestUtil.h"
#include "TestSupport.h"
#include "thead/labels/LabelFormat.h"

using namespace thead::core;

namespace {

bool havePraat() { return thead::test::runCommand("command -v praat").status == 0; }

std::string fixed6(double v) {
  if (v == 0) return "0";  // Praat's fixed$ prints zero without decimals
  char b[32];
  std::snprintf(b, sizeof b, "%.6f", v);
  return b;
}

/// What print-textgrid.praat should print for a timeline (gaps as empty intervals).
std::string expectedPraatOutput(const LabelTimeline& tl) {
  std::string o = "tiers " + std::to_string(tl.tiers.size()) + "\n";
  for (const auto& t : tl.tiers) {
    if (t.kind == TierKind::Interval) {
      std::vector<LabelInterval> filled;
      Seconds at = tl.extent.begin;
      for (const auto& iv : t.intervals) {
        if (iv.range.begin > at) filled.push_back({{at, iv.range.begin}, ""});
        filled.push_back(iv);
        at = iv.range.end;
      }
      if (tl.extent.end > at) filled.push_back({{at, tl.extent.end}, ""});
      o += "tier " + t.name + " interval " + std::to_string(filled.size()) + "\n";
      for (const auto& iv : filled)
        o += fixed6(iv.range.begin.count()) + " " + fixed6(iv.range.end.count()) + " " + iv.text + "\n";
    } else {
      o += "tier " + t.name + " point " + std::to_string(t.points.size()) + "\n";
      for (const auto& p : t.points) o += fixed6(p.time.count()) + " " + p.text + "\n";
    }
  }
  return o;
}

}  // namespace

class PraatReads : public ::testing::TestWithParam<std::tuple<LabelFormat, TextEncoding>> {};

TEST_P(PraatReads, OurTextGrid) {
  if (!havePraat()) GTEST_SKIP() << "praat is not installed (scripts/install-deps.sh installs it)";
  auto [format, encoding] = GetParam();
  thead::test::TempDir dir;
  LabelTimeline tl = thead::test::sampleTimeline();
  LabelWriteOptions wo;
  wo.format = format;
  wo.encoding = encoding;
  auto file = dir / "sample.TextGrid";
  writeLabels(tl, file, wo);
  auto script = thead::test::sourceDir() / "tests/data/print-textgrid.praat";
  auto r = thead::test::runCommand("praat --run '" + script.string() + "' '" + file.string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output, expectedPraatOutput(tl));
}

INSTANTIATE_TEST_SUITE_P(Layouts, PraatReads,
                         ::testing::Combine(::testing::Values(LabelFormat::TextGridLong, LabelFormat::TextGridShort),
                                            ::testing::Values(TextEncoding::Utf8, TextEncoding::Utf16BE,
                                                              TextEncoding::Utf16LE)),
                         thead::test::formatEncodingName);

TEST(PraatWrites, WeReadPraatsOwnTextGrid) {
  if (!havePraat()) GTEST_SKIP() << "praat is not installed";
  thead::test::TempDir dir;
  // Praat creates a TextGrid, labels it (non-ASCII makes it choose UTF-16) and saves it in both layouts.
  std::string script =
      "tg = Create TextGrid: 0, 2, \"words tones\", \"tones\"\n"
      "Insert boundary: 1, 0.5\nInsert boundary: 1, 1.25\n"
      "Set interval text: 1, 2, \"Z\xC3\xBCrich \"\"zoo\"\"\"\n"
      "Insert point: 2, 0.75, \"H*\"\n"
      "Save as text file: \"" +
      (dir / "long.TextGrid").string() +
      "\"\n"
      "Save as short text file: \"" +
      (dir / "short.TextGrid").string() + "\"\n";
  thead::test::writeBytes(dir / "make.praat", script);
  auto r = thead::test::runCommand("praat --run '" + (dir / "make.praat").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* name : {"long.TextGrid", "short.TextGrid"}) {
    LabelTimeline tl = readLabels(dir / name);
    ASSERT_EQ(tl.tiers.size(), 2u) << name;
    EXPECT_EQ(tl.tiers[0].name, "words");
    ASSERT_EQ(tl.tiers[0].intervals.size(), 1u);  // empty intervals are gaps
    EXPECT_EQ(tl.tiers[0].intervals[0].text, "Z\xC3\xBCrich \"zoo\"");
    EXPECT_DOUBLE_EQ(tl.tiers[0].intervals[0].range.begin.count(), 0.5);
    EXPECT_DOUBLE_EQ(tl.tiers[0].intervals[0].range.end.count(), 1.25);
    ASSERT_EQ(tl.tiers[1].kind, TierKind::Point);
    EXPECT_EQ(tl.tiers[1].points.at(0).text, "H*");
    EXPECT_DOUBLE_EQ(tl.extent.end.count(), 2.0);
  }
}
