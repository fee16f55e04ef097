#include <gtest/gtest.h>

#include "LabelTestUtil.h"
#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/labels/LabelFormat.h"

using namespace thead::core;
using thead::test::TempDir;

TEST(Audacity, RoundTripOfIntervalAndPointTracks) {
  TempDir dir;
  LabelTimeline tl = thead::test::sampleTimeline();
  for (const char* tier : {"words", "tones"}) {
    LabelWriteOptions wo;
    wo.tier = tier;
    writeLabels(tl, dir / "l.txt", wo);
    LabelReadOptions ro;
    ro.tierName = tier;
    LabelTimeline back = readLabels(dir / "l.txt", ro);
    ASSERT_EQ(back.tiers.size(), 1u);
    const Tier& orig = *tl.findTier(tier);
    EXPECT_EQ(back.tiers[0].kind, orig.kind);
    if (orig.kind == TierKind::Interval) {
      ASSERT_NO_FATAL_FAILURE(thead::test::expectSameIntervals(back.tiers[0], orig, thead::test::kSixDecimalTolerance));
    } else {
      ASSERT_EQ(back.tiers[0].points.size(), orig.points.size());
      EXPECT_EQ(back.tiers[0].points[1].text, "L-L%");
    }
  }
}

TEST(Audacity, SkipsSpectralLinesAndReadsAudacityOutput) {
  const char* text = "0.500000\t1.250000\thello world\n\\\t100.0\t2000.0\n1.250000\t1.250000\tpoint\n";
  LabelTimeline tl = parseLabels(text, "track.txt");
  ASSERT_EQ(tl.tiers.size(), 1u);
  EXPECT_EQ(tl.tiers[0].name, "track");
  ASSERT_EQ(tl.tiers[0].intervals.size(), 2u);
  EXPECT_EQ(tl.tiers[0].intervals[0].text, "hello world");
  EXPECT_DOUBLE_EQ(tl.tiers[0].intervals[1].range.begin.count(), 1.25);
}

TEST(Audacity, BadLinesAreNamed) {
  try {
    parseLabels("0.1\t0.2\tok\n0.3\tx\tbad\n", "t.txt", {LabelFormat::Audacity});
    FAIL();
  } catch (const DataError& e) {
    EXPECT_EQ(e.context().line, 2);
  }
  EXPECT_THROW(parseLabels("0.1\t0.5\ta\n0.3\t0.6\tb\n", "t.txt", {LabelFormat::Audacity}), DataError);  // overlap
}

TEST(GridAlign, RoundTripInIntegerUnits) {
  const char* text =
      "0 23750 sil\n23750 29500 bin\n29500 34000 blue\n34000 35500 at\n35500 41000 f\n"
      "41000 47250 two\n47250 53000 now\n53000 74500 sil\n";
  LabelTimeline tl = parseLabels(text, "bbaf2n.align");
  ASSERT_EQ(tl.tiers.size(), 1u);
  EXPECT_EQ(tl.tiers[0].name, "words");
  EXPECT_DOUBLE_EQ(tl.tiers[0].intervals[1].range.begin.count(), 0.95);
  EXPECT_DOUBLE_EQ(tl.extent.end.count(), 2.98);
  EXPECT_EQ(formatLabels(tl, LabelFormat::GridAlign), text);
}

TEST(GridAlign, GapsBecomeSilence) {
  LabelTimeline tl = thead::test::sampleTimeline();
  std::string text = formatLabels(tl, LabelFormat::GridAlign);
  EXPECT_EQ(text, "0 2500 sil\n2500 13750 boy\n13750 17500 sil\n17500 30000 Z\xC3\xBCrich \"zoo\"\n30000 37500 sil\n");
}

TEST(Timit, PhnAndWrdInSamples) {
  const char* phn = "0 2200 h#\n2200 2600 d\n2600 4280 ow\n";
  LabelTimeline tl = parseLabels(phn, "sa2.phn");
  EXPECT_EQ(tl.tiers[0].name, "phones");
  EXPECT_DOUBLE_EQ(tl.tiers[0].intervals[1].range.begin.count(), 2200.0 / 16000.0);
  LabelWriteOptions wo;
  EXPECT_EQ(formatLabels(tl, LabelFormat::TimitPhn, wo), phn);
  LabelReadOptions ro;
  ro.timitSampleRate = 8000;
  EXPECT_DOUBLE_EQ(parseLabels(phn, "sa2.phn", ro).extent.end.count(), 4280.0 / 8000.0);
  LabelTimeline w = parseLabels("2200 4760 don't\n4760 9000 ask\n", "sa2.wrd");
  EXPECT_EQ(w.tiers[0].name, "words");
  EXPECT_EQ(w.tiers[0].intervals[0].text, "don't");
}

TEST(UnitFiles, MalformedLinesAreNamed) {
  struct Case {
    const char* text;
    int line;
    const char* fragment;
  } cases[] = {{"0 10 a\n10 x b\n", 2, "whole numbers"},
               {"0 10 a\n5 20 b\n", 2, "overlaps"},
               {"0 10 a\n30 20 b\n", 2, "ends before"},
               {"0 10\n", 1, "expected"}};
  for (const auto& c : cases) {
    try {
      parseLabels(c.text, "x.align");
      ADD_FAILURE() << c.text;
    } catch (const DataError& e) {
      EXPECT_EQ(e.context().line, c.line) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.fragment), std::string::npos) << e.what();
    }
  }
}

TEST(Detection, FromContentAndExtension) {
  EXPECT_EQ(detectFormat("a.lab", "1.0 : SIL : sil : <SIL>\n"), LabelFormat::Thesis);
  EXPECT_EQ(detectFormat("a.phn", "separator : file x\n"), LabelFormat::Thesis);
  EXPECT_EQ(detectFormat("a.phn", "0 2200 h#\n"), LabelFormat::TimitPhn);
  EXPECT_EQ(detectFormat("a.wrd", "0 2200 she\n"), LabelFormat::TimitWrd);
  EXPECT_EQ(detectFormat("a.align", "0 2200 sil\n"), LabelFormat::GridAlign);
  EXPECT_EQ(detectFormat("a.txt", "0.1\t0.2\tx\n"), LabelFormat::Audacity);
  EXPECT_FALSE(detectFormat("a.txt", "hello there\n"));
  EXPECT_THROW(parseLabels("hello there\n", "a.txt"), DataError);
  EXPECT_EQ(formatForExtension("x.TextGrid"), LabelFormat::TextGridLong);
  EXPECT_FALSE(formatForExtension("x.docx"));
  EXPECT_EQ(formatFromName("praat"), LabelFormat::TextGridLong);
  EXPECT_FALSE(formatFromName("word"));
}

TEST(Writing, UnknownExtensionAndMissingTierAreClearErrors) {
  TempDir dir;
  LabelTimeline tl = thead::test::sampleTimeline();
  EXPECT_THROW(writeLabels(tl, dir / "x.docx"), DataError);
  LabelWriteOptions wo;
  wo.tier = "nosuchtier";
  try {
    writeLabels(tl, dir / "x.txt", wo);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("phones, words, tones"), std::string::npos) << e.what();
  }
  LabelWriteOptions utf16;
  utf16.format = LabelFormat::Audacity;
  utf16.encoding = TextEncoding::Utf16BE;
  EXPECT_THROW(writeLabels(tl, dir / "x.txt", utf16), DataError);
  EXPECT_FALSE(std::filesystem::exists(dir / "x.txt"));
}

TEST(Timeline, InvariantsAreChecked) {
  LabelTimeline tl = thead::test::sampleTimeline();
  EXPECT_FALSE(tl.problem());
  tl.tiers[0].intervals[1].range.begin = Seconds(0.2);  // overlaps the first
  auto p = tl.problem();
  ASSERT_TRUE(p);
  EXPECT_NE(p->find("phones"), std::string::npos);
  EXPECT_THROW(formatLabels(tl, LabelFormat::TextGridLong), DataError);
  const LabelTimeline sample = thead::test::sampleTimeline();
  const Tier& w = sample.tiers[1];
  EXPECT_EQ(w.intervalAt(Seconds(0.3))->text, "boy");
  EXPECT_EQ(w.intervalAt(Seconds(0.6)), nullptr);
}
