#include <gtest/gtest.h>

#include "TestSupport.h"
#include "thead/labels/LabelFormat.h"
#include "thead/phonetics/PhoneSet.h"

using namespace thead::core;

namespace {
std::vector<Phoneme> units(PhoneSet s, const char* label) { return mapPhone(s, label).units; }
using P = Phoneme;
}  // namespace

TEST(PhoneSet, Cmu) {
  EXPECT_EQ(units(PhoneSet::Cmu, "AH0"), std::vector<P>{P::Ax});
  EXPECT_EQ(units(PhoneSet::Cmu, "AH1"), std::vector<P>{P::Ah});
  EXPECT_EQ(units(PhoneSet::Cmu, "AH"), std::vector<P>{P::Ah});
  EXPECT_EQ(units(PhoneSet::Cmu, "OY2"), (std::vector<P>{P::Ao, P::Y}));
  EXPECT_EQ(units(PhoneSet::Cmu, "ER"), (std::vector<P>{P::Ax, P::R}));
  EXPECT_EQ(units(PhoneSet::Cmu, "HH"), std::vector<P>{P::Hh});
  EXPECT_FALSE(mapPhone(PhoneSet::Cmu, "Q").known());
  EXPECT_FALSE(mapPhone(PhoneSet::Cmu, "XX").known());
}

TEST(PhoneSet, Flite) {
  EXPECT_EQ(units(PhoneSet::Flite, "pau"), std::vector<P>{P::Sil});
  EXPECT_EQ(units(PhoneSet::Flite, "ax"), std::vector<P>{P::Ax});
  EXPECT_EQ(units(PhoneSet::Flite, "axr"), (std::vector<P>{P::Ax, P::R}));
  EXPECT_EQ(units(PhoneSet::Flite, "ay"), (std::vector<P>{P::Aa, P::Y}));
}

TEST(PhoneSet, TimitAllSixtyOneLabelsMap) {
  const char* labels[] = {"b",   "d",  "g",  "p",   "t",   "k",    "dx",  "q",   "bcl", "dcl", "gcl", "pcl", "tcl",
                          "kcl", "jh", "ch", "s",   "sh",  "z",    "zh",  "f",   "th",  "v",   "dh",  "m",   "n",
                          "ng",  "em", "en", "eng", "nx",  "l",    "r",   "w",   "y",   "hh",  "hv",  "el",  "iy",
                          "ih",  "eh", "ey", "ae",  "aa",  "aw",   "ay",  "ah",  "ao",  "oy",  "ow",  "uh",  "uw",
                          "ux",  "er", "ax", "ix",  "axr", "ax-h", "pau", "epi", "h#"};
  EXPECT_EQ(sizeof labels / sizeof labels[0], 61u);
  for (const char* l : labels) EXPECT_TRUE(mapPhone(PhoneSet::Timit, l).known()) << l;
  EXPECT_TRUE(mapPhone(PhoneSet::Timit, "bcl").closure);
  EXPECT_EQ(units(PhoneSet::Timit, "h#"), std::vector<P>{P::Sil});
  EXPECT_EQ(units(PhoneSet::Timit, "epi"), std::vector<P>{P::Sil});
}

TEST(PhoneSet, ClosuresFoldIntoTheirStops) {
  Tier t = Tier::intervalTier("phones");
  auto add = [&](double b, double e, const char* l) { t.intervals.push_back({{Seconds(b), Seconds(e)}, l}); };
  add(0.0, 0.1, "h#");
  add(0.1, 0.15, "bcl");
  add(0.15, 0.17, "b");
  add(0.17, 0.3, "oy");
  add(0.3, 0.35, "tcl");  // unreleased: becomes t
  add(0.35, 0.4, "dcl");
  add(0.4, 0.45, "jh");  // affricate released from a d closure
  add(0.45, 0.5, "pau");
  add(0.5, 0.6, "h#");
  EXPECT_EQ(guessPhoneSet(t), PhoneSet::Timit);
  ThesisPhoneTier r = toThesisPhones(t, PhoneSet::Timit);
  EXPECT_TRUE(r.unknownLabels.empty());
  std::vector<std::string> labels;
  for (const auto& iv : r.tier.intervals) labels.push_back(iv.text);
  EXPECT_EQ(labels, (std::vector<std::string>{"sil", "b", "ao", "y", "t", "jh", "sil"}));
  EXPECT_DOUBLE_EQ(r.tier.intervals[1].range.begin.count(), 0.1);  // the closure's start
  EXPECT_DOUBLE_EQ(r.tier.intervals[1].range.end.count(), 0.17);
  EXPECT_DOUBLE_EQ(r.tier.intervals[2].range.end.count(), 0.235);  // diphthong split at its midpoint
  EXPECT_DOUBLE_EQ(r.tier.intervals[6].range.end.count(), 0.6);    // silences merged
}

TEST(PhoneSet, UnknownLabelsAreKeptAndListed) {
  Tier t = Tier::intervalTier("phones");
  t.intervals = {{{Seconds(0), Seconds(1)}, "zz"}, {{Seconds(1), Seconds(2)}, "aa"}};
  ThesisPhoneTier r = toThesisPhones(t, PhoneSet::Thesis);
  EXPECT_EQ(r.unknownLabels, std::vector<std::string>{"zz"});
  EXPECT_EQ(r.tier.intervals[0].text, "zz");
}

TEST(PhoneSet, RealTimitFilesMapCompletely) {
  THEAD_REQUIRE_SHARED_DATA(dir, "timit-sample");
  int files = 0;
  size_t before = 0, after = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (e.path().extension() != ".phn") continue;
    ++files;
    LabelTimeline tl = readLabels(e.path(), {LabelFormat::TimitPhn});
    ThesisPhoneTier r = toThesisPhones(*tl.phones(), guessPhoneSet(*tl.phones()));
    EXPECT_TRUE(r.unknownLabels.empty()) << e.path();
    EXPECT_FALSE(r.tier.problem()) << e.path();
    for (const auto& iv : r.tier.intervals) EXPECT_TRUE(phonemeFromName(iv.text)) << iv.text;
    // The mapped tier covers the same time as the original.
    EXPECT_DOUBLE_EQ(r.tier.intervals.back().range.end.count(), tl.phones()->intervals.back().range.end.count());
    before += tl.phones()->intervals.size();
    after += r.tier.intervals.size();
  }
  EXPECT_EQ(files, 28);
  EXPECT_LT(after, before);  // closures folded
}
