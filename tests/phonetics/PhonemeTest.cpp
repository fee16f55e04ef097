#include <set>

#include <gtest/gtest.h>

#include "thead/phonetics/Phoneme.h"

using namespace thead::core;

TEST(Phoneme, ThirtySixUnitsPlusSilence) {
  int vowels = 0, consonants = 0;
  std::set<std::string_view> names;
  for (const auto& p : phonemeTable()) {
    names.insert(p.name);
    if (p.kind == PhonemeKind::Vowel) ++vowels;
    if (p.kind == PhonemeKind::Consonant) ++consonants;
    EXPECT_EQ(phonemeFromName(p.name), p.phoneme);
  }
  EXPECT_EQ(vowels, 11);      // Fig. 2.6 vowels
  EXPECT_EQ(consonants, 25);  // Fig. 2.6 consonants
  EXPECT_EQ(vowels + consonants, kSpeechPhonemeCount);
  EXPECT_EQ(names.size(), static_cast<size_t>(kPhonemeCount));
}

TEST(Phoneme, DiphthongsSplitAsInTheThesis) {
  auto boy = splitDiphthong("oy");  // "boy" = b ao y (§2.4.2)
  ASSERT_TRUE(boy);
  EXPECT_EQ((*boy)[0], Phoneme::Ao);
  EXPECT_EQ((*boy)[1], Phoneme::Y);
  for (const char* d : {"aw", "ay", "ey", "oy", "el", "en", "em", "er"}) {
    EXPECT_TRUE(splitDiphthong(d)) << d;
    EXPECT_FALSE(phonemeFromName(d)) << d;
  }
  EXPECT_FALSE(splitDiphthong("aa"));
  EXPECT_EQ(phonemeFromName("SIL"), Phoneme::Sil);
  EXPECT_EQ(phonemeFromName(" Sh "), Phoneme::Sh);
  EXPECT_FALSE(phonemeFromName("xx"));
}
