#include <gtest/gtest.h>

#include "LabelTestUtil.h"
#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/labels/LabelFormat.h"

using namespace thead::core;
using thead::test::TempDir;

class TextGridRoundTrip : public ::testing::TestWithParam<std::tuple<LabelFormat, TextEncoding>> {};

TEST_P(TextGridRoundTrip, WritesAndReadsBackExactly) {
  auto [format, encoding] = GetParam();
  TempDir dir;
  LabelTimeline tl = thead::test::sampleTimeline();
  LabelWriteOptions wo;
  wo.format = format;
  wo.encoding = encoding;
  writeLabels(tl, dir / "a.TextGrid", wo);
  LabelTimeline back = readLabels(dir / "a.TextGrid");
  EXPECT_EQ(back, tl);  // shortest round-trip number format: times come back bit for bit
  EXPECT_EQ(detectFormat(dir / "a.TextGrid", readTextFile(dir / "a.TextGrid").utf8), format);
}

INSTANTIATE_TEST_SUITE_P(AllLayouts, TextGridRoundTrip,
                         ::testing::Combine(::testing::Values(LabelFormat::TextGridLong, LabelFormat::TextGridShort),
                                            ::testing::Values(TextEncoding::Utf8, TextEncoding::Utf8WithBom,
                                                              TextEncoding::Utf16BE, TextEncoding::Utf16LE)),
                         thead::test::formatEncodingName);

TEST(TextGrid, GapsAreWrittenAsEmptyIntervalsCoveringTheTier) {
  LabelTimeline tl = thead::test::sampleTimeline();
  std::string text = formatLabels(tl, LabelFormat::TextGridLong);
  // phones: gap 0-0.1, 5 phones, gap 0.55-0.7, gap 1.2-1.5 -> 8 intervals.
  EXPECT_NE(text.find("intervals: size = 8"), std::string::npos);
  EXPECT_NE(text.find("text = \"Z\xC3\xBCrich \"\"zoo\"\"\""), std::string::npos);  // quotes doubled
  EXPECT_NE(text.find("class = \"TextTier\""), std::string::npos);
}

TEST(TextGrid, ReadsAPraatStyleShortFileWithMultiLineLabel) {
  const char* text =
      "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n0\n2\n<exists>\n1\n\"IntervalTier\"\n\"w\"\n0\n2\n2\n"
      "0\n1\n\"two\nlines\"\n1\n2\n\"\"\n";
  LabelTimeline tl = parseLabels(text, "x.TextGrid");
  ASSERT_EQ(tl.tiers.size(), 1u);
  ASSERT_EQ(tl.tiers[0].intervals.size(), 1u);
  EXPECT_EQ(tl.tiers[0].intervals[0].text, "two\nlines");
  EXPECT_DOUBLE_EQ(tl.extent.end.count(), 2.0);
}

TEST(TextGrid, NoTiers) {
  LabelTimeline tl;
  tl.extent = {Seconds(0), Seconds(3)};
  for (auto f : {LabelFormat::TextGridLong, LabelFormat::TextGridShort}) {
    LabelTimeline back = parseLabels(formatLabels(tl, f), "e.TextGrid");
    EXPECT_TRUE(back.tiers.empty());
    EXPECT_DOUBLE_EQ(back.extent.end.count(), 3.0);
  }
}

namespace {
void expectErrorAtLine(const std::string& text, int line, const std::string& fragment) {
  try {
    parseLabels(text, "bad.TextGrid");
    FAIL() << "no error for: " << text;
  } catch (const DataError& e) {
    EXPECT_EQ(e.context().file, "bad.TextGrid");
    ASSERT_TRUE(e.context().line.has_value()) << e.what();
    EXPECT_EQ(*e.context().line, line) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}
const std::string kHead = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n";
}  // namespace

TEST(TextGrid, MalformedInputNamesTheLine) {
  ASSERT_NO_FATAL_FAILURE(expectErrorAtLine(
      kHead + "0\n1\n<exists>\n1\n\"IntervalTier\"\n\"w\"\n0\n1\n1\n0\n1\n\"never closed\n", 15, "never ends"));
  ASSERT_NO_FATAL_FAILURE(
      expectErrorAtLine(kHead + "0\n1\n<exists>\n2\n\"IntervalTier\"\n\"w\"\n0\n1\n0\n", 12, "file ends"));
  ASSERT_NO_FATAL_FAILURE(
      expectErrorAtLine(kHead + "0\n1\n<exists>\n1\n\"Circle\"\n\"w\"\n0\n1\n0\n", 8, "unknown tier class"));
  ASSERT_NO_FATAL_FAILURE(expectErrorAtLine(
      kHead + "0\n1\n<exists>\n1\n\"IntervalTier\"\n\"w\"\n0\n1\n1\n0.5\n0.2\n\"x\"\n", 13, "ends before it starts"));
  ASSERT_NO_FATAL_FAILURE(
      expectErrorAtLine("File type = \"ooTextFile\"\nObject class = \"Sound\"\n", 2, "expected \"TextGrid\""));
}

TEST(TextGrid, EmptyFileIsAClearError) {
  TempDir dir;
  thead::test::writeBytes(dir / "empty.TextGrid", "");
  try {
    readLabels(dir / "empty.TextGrid");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("empty"), std::string::npos);
  }
}
