#include <gtest/gtest.h>

#include "thead/phonetics/Syllabifier.h"

using namespace thead::core;
using P = Phoneme;

TEST(Syllabifier, MaximalOnset) {
  // "extra" eh k s t r ax -> eh k | s t r ax
  std::vector<P> extra{P::Eh, P::K, P::S, P::T, P::R, P::Ax};
  EXPECT_EQ(syllableStarts(extra), (std::vector<size_t>{0, 2}));
  // "battle" b ae t ax l -> b ae | t ax l
  std::vector<P> battle{P::B, P::Ae, P::T, P::Ax, P::L};
  EXPECT_EQ(syllableStarts(battle), (std::vector<size_t>{0, 2}));
  // "biting" b aa y t ih ng -> b aa y | t ih ng (y t is no onset)
  std::vector<P> biting{P::B, P::Aa, P::Y, P::T, P::Ih, P::Ng};
  EXPECT_EQ(syllableStarts(biting), (std::vector<size_t>{0, 3}));
  // "singer" s ih ng ax r -> s ih ng | ax r (ng is no onset)
  std::vector<P> singer{P::S, P::Ih, P::Ng, P::Ax, P::R};
  EXPECT_EQ(syllableStarts(singer), (std::vector<size_t>{0, 3}));
  EXPECT_EQ(syllableStarts(std::vector<P>{P::S, P::T}), (std::vector<size_t>{0}));
  EXPECT_TRUE(syllableStarts(std::vector<P>{}).empty());
}

TEST(Syllabifier, Onsets) {
  EXPECT_TRUE(isLegalOnset(std::vector<P>{P::S, P::T, P::R}));
  EXPECT_TRUE(isLegalOnset(std::vector<P>{P::P, P::L}));
  EXPECT_FALSE(isLegalOnset(std::vector<P>{P::T, P::L}));
  EXPECT_FALSE(isLegalOnset(std::vector<P>{P::Ng}));
}

TEST(Syllabifier, TierFromPhonesAndWords) {
  Tier ph = Tier::intervalTier("phones");
  const char* labels[] = {"pau", "b", "ae", "t", "ax", "l", "pau"};
  for (int i = 0; i < 7; ++i) ph.intervals.push_back({{Seconds(0.1 * i), Seconds(0.1 * (i + 1))}, labels[i]});
  Tier w = Tier::intervalTier("words");
  w.intervals = {{{Seconds(0.1), Seconds(0.6)}, "battle"}};
  Tier s = syllabifyTier(ph, w, PhoneSet::Flite);
  ASSERT_EQ(s.intervals.size(), 2u);
  EXPECT_EQ(s.intervals[0].text, "b ae");
  EXPECT_EQ(s.intervals[1].text, "t ax l");
  EXPECT_DOUBLE_EQ(s.intervals[1].range.begin.count(), 0.3);
  EXPECT_DOUBLE_EQ(s.intervals[1].range.end.count(), 0.6);
}
