// Boundary moves and relabelling as the examiner makes them: aligned tiers move together, an
// impossible move changes nothing and says why.
#include <gtest/gtest.h>

#include "thead/labels/LabelEdit.h"

namespace thead::core {
namespace {

LabelTimeline twoWords() {
  // words: "bob" [0.1, 0.4), "sat" [0.4, 0.7); phones: b o b | s a t
  LabelTimeline tl;
  tl.extent = {Seconds(0.0), Seconds(0.8)};
  Tier phones = Tier::intervalTier("phones"), words = Tier::intervalTier("words");
  const double e[] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7};
  const char* p[] = {"b", "ao", "b", "s", "ae", "t"};
  for (int i = 0; i < 6; ++i) phones.intervals.push_back({{Seconds(e[i]), Seconds(e[i + 1])}, p[i]});
  words.intervals.push_back({{Seconds(0.1), Seconds(0.4)}, "bob"});
  words.intervals.push_back({{Seconds(0.4), Seconds(0.7)}, "sat"});
  tl.tiers = {phones, words};
  return tl;
}

TEST(LabelEdit, AWordBoundaryMovesWithItsPhoneBoundary) {
  LabelTimeline tl = twoWords();
  EXPECT_EQ(boundaries(*tl.phones()).size(), 7u);
  ASSERT_EQ(moveBoundary(tl, "phones", Seconds(0.4), Seconds(0.43)), std::nullopt);
  EXPECT_DOUBLE_EQ(tl.phones()->intervals[2].range.end.count(), 0.43);
  EXPECT_DOUBLE_EQ(tl.phones()->intervals[3].range.begin.count(), 0.43);
  EXPECT_DOUBLE_EQ(tl.words()->intervals[0].range.end.count(), 0.43);
  EXPECT_DOUBLE_EQ(tl.words()->intervals[1].range.begin.count(), 0.43);
  // Inside a word only the phones move.
  ASSERT_EQ(moveBoundary(tl, "phones", Seconds(0.2), Seconds(0.18)), std::nullopt);
  EXPECT_DOUBLE_EQ(tl.phones()->intervals[0].range.end.count(), 0.18);
  EXPECT_DOUBLE_EQ(tl.words()->intervals[0].range.begin.count(), 0.1);
  // The first edge can move too (the leading silence grows or shrinks).
  EXPECT_EQ(moveBoundary(tl, "words", Seconds(0.1), Seconds(0.12)), std::nullopt);
  EXPECT_DOUBLE_EQ(tl.phones()->intervals[0].range.begin.count(), 0.12);
}

TEST(LabelEdit, AnImpossibleMoveChangesNothingAndSaysWhy) {
  const LabelTimeline before = twoWords();
  LabelTimeline tl = before;
  auto why = moveBoundary(tl, "phones", Seconds(0.4), Seconds(0.52));  // past "s"
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("\"s\""), std::string::npos) << *why;
  EXPECT_EQ(tl, before);
  EXPECT_TRUE(moveBoundary(tl, "phones", Seconds(0.4), Seconds(0.498)).has_value());  // leaves "s" 2 ms
  EXPECT_TRUE(moveBoundary(tl, "phones", Seconds(0.45), Seconds(0.46)).has_value());  // no boundary there
  EXPECT_TRUE(moveBoundary(tl, "accents", Seconds(0.4), Seconds(0.41)).has_value());  // no such tier
  EXPECT_TRUE(moveBoundary(tl, "phones", Seconds(0.7), Seconds(0.9)).has_value());    // outside the recording
  EXPECT_EQ(tl, before);
}

TEST(LabelEdit, RelabelSetsTheTextAndRefusesAnEmptyOne) {
  LabelTimeline tl = twoWords();
  EXPECT_EQ(relabel(tl, "phones", 1, "aa"), std::nullopt);
  EXPECT_EQ(tl.phones()->intervals[1].text, "aa");
  EXPECT_TRUE(relabel(tl, "phones", 1, "").has_value());
  EXPECT_TRUE(relabel(tl, "phones", 9, "x").has_value());
  EXPECT_EQ(tl.phones()->intervals[1].text, "aa");
}

}  // namespace
}  // namespace thead::core
