#include <gtest/gtest.h>

#include "LabelTestUtil.h"
#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/labels/LabelFormat.h"

using namespace thead::core;

namespace {
LabelTimeline fig215() { return readLabels(thead::test::sourceDir() / "resources/samples/fig2-15.phn"); }
}  // namespace

TEST(ThesisFile, ReadsFigure215) {
  LabelTimeline tl = fig215();
  ASSERT_NE(tl.phones(), nullptr);
  ASSERT_NE(tl.words(), nullptr);
  ASSERT_NE(tl.syllables(), nullptr);
  const Tier& ph = *tl.phones();
  EXPECT_EQ(ph.intervals.size(), 20u);  // 15 phones and 5 silences; two trailing SILs stay separate
  EXPECT_EQ(ph.intervals.front().text, "SIL");
  EXPECT_DOUBLE_EQ(ph.intervals.front().range.end.count(), 1.09);
  EXPECT_EQ(ph.intervals[1].text, "dh");
  EXPECT_DOUBLE_EQ(ph.intervals[1].range.begin.count(), 1.09);
  EXPECT_DOUBLE_EQ(ph.intervals[1].range.end.count(), 1.16);
  std::vector<std::string> words;
  for (const auto& w : tl.words()->intervals) words.push_back(w.text);
  EXPECT_EQ(words, (std::vector<std::string>{"the", "duke", "did", "a", "good", "job"}));
  const auto& duke = tl.words()->intervals[1];
  EXPECT_DOUBLE_EQ(duke.range.begin.count(), 1.31);
  EXPECT_DOUBLE_EQ(duke.range.end.count(), 1.68);
  EXPECT_EQ(tl.syllables()->intervals[1].text, "d uw k");
  EXPECT_DOUBLE_EQ(tl.extent.end.count(), 3.35);
}

TEST(ThesisFile, WritesFigure215BackLineForLine) {
  std::string original = readTextFile(thead::test::sourceDir() / "resources/samples/fig2-15.phn").utf8;
  LabelWriteOptions wo;
  wo.sentenceName = "s101_279.ar";
  std::string written = formatLabels(fig215(), LabelFormat::Thesis, wo);
  EXPECT_EQ(written, original);
}

TEST(ThesisFile, PolysyllabicWordsNumberTheirSyllables) {
  LabelTimeline tl;
  tl.extent = {Seconds(0), Seconds(1)};
  Tier ph = Tier::intervalTier("phones");
  const char* labels[] = {"b", "ae", "t", "ax", "l"};
  for (int i = 0; i < 5; ++i) ph.intervals.push_back({{Seconds(0.1 * i), Seconds(0.1 * (i + 1))}, labels[i]});
  Tier syl = Tier::intervalTier("syllables");
  syl.intervals = {{{Seconds(0), Seconds(0.2)}, "b ae"}, {{Seconds(0.2), Seconds(0.5)}, "t ax l"}};
  Tier w = Tier::intervalTier("words");
  w.intervals = {{{Seconds(0), Seconds(0.5)}, "battle"}};
  tl.tiers = {ph, syl, w};
  std::string text = formatLabels(tl, LabelFormat::Thesis);
  EXPECT_NE(text.find("0.200000 : ae : 1 :\n- : : 0 :\n"), std::string::npos) << text;
  EXPECT_NE(text.find("0.500000 : l : 2 : battle\n- : : 1 :\n"), std::string::npos) << text;
  EXPECT_NE(text.find("1.000000 : SIL : sil : <SIL>"), std::string::npos) << text;  // gap to the extent
  LabelTimeline back = parseLabels(text, "b.phn");
  ASSERT_NO_FATAL_FAILURE(thead::test::expectSameIntervals(*back.syllables(), syl, thead::test::kSixDecimalTolerance));
  ASSERT_NO_FATAL_FAILURE(thead::test::expectSameIntervals(*back.words(), w, thead::test::kSixDecimalTolerance));
}

TEST(ThesisFile, MalformedLinesAreNamed) {
  struct Case {
    const char* text;
    int line;
    const char* fragment;
  } cases[] = {
      {"1.0 : SIL : sil : <SIL>\nabc : d : :\n", 2, "not a number"},
      {"1.0 : SIL : sil : <SIL>\n0.5 : d : :\n", 2, "goes backwards"},
      {"separator : file x\n1.0 : : :\n", 2, "phone name is missing"},
      {"1.0 : d : x : word\n", 1, "not a whole number"},
      {"1.0\n", 1, "expected"},
  };
  for (const auto& c : cases) {
    try {
      parseLabels(c.text, "bad.phn", {LabelFormat::Thesis});
      ADD_FAILURE() << "no error for " << c.text;
    } catch (const DataError& e) {
      ASSERT_TRUE(e.context().line) << e.what();
      EXPECT_EQ(*e.context().line, c.line) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.fragment), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.phn"), std::string::npos);
    }
  }
}

TEST(ThesisFile, NeedsAPhoneTierToWrite) {
  LabelTimeline tl;
  tl.tiers.push_back(Tier::intervalTier("words"));
  EXPECT_THROW(formatLabels(tl, LabelFormat::Thesis), DataError);
}
