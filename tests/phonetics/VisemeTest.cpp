#include <gtest/gtest.h>

#include "thead/base/Error.h"
#include "thead/phonetics/VisemeHierarchy.h"

using namespace thead::core;

TEST(Visemes, BuiltinLevelsHaveTheThesisCounts) {
  const auto& v = VisemeHierarchy::builtin();
  ASSERT_EQ(v.levelCount(), 5);
  const int counts[] = {25, 20, 18, 10, 7};  // §2.4.4
  for (int l = 0; l < 5; ++l) EXPECT_EQ(v.classCount(l), counts[l]) << l;
}

TEST(Visemes, EveryLevelPartitionsThePhonemesAndMergesWholeClasses) {
  const auto& v = VisemeHierarchy::builtin();
  for (int l = 0; l < v.levelCount(); ++l) {
    size_t members = 0;
    for (const auto& c : v.classes(l)) {
      members += c.members.size();
      EXPECT_FALSE(c.comment.empty()) << "level " << l << " class " << c.name << " has no comment";
      if (c.members.size() > 1) EXPECT_TRUE(std::isupper(static_cast<unsigned char>(c.name[0]))) << c.name;
    }
    EXPECT_EQ(members, static_cast<size_t>(kSpeechPhonemeCount));
    EXPECT_EQ(v.classOf(l, Phoneme::Sil), VisemeHierarchy::kSilenceClass);
    EXPECT_EQ(v.className(l, Phoneme::Sil), "sil");
  }
  for (int l = 1; l < v.levelCount(); ++l)
    for (const auto& a : phonemeTable())
      for (const auto& b : phonemeTable())
        if (a.phoneme != Phoneme::Sil && b.phoneme != Phoneme::Sil &&
            v.classOf(l - 1, a.phoneme) == v.classOf(l - 1, b.phoneme))
          EXPECT_EQ(v.classOf(l, a.phoneme), v.classOf(l, b.phoneme)) << a.name << " " << b.name << " level " << l;
}

TEST(Visemes, ArticulatoryGroupsHoldAtEveryLevel) {
  const auto& v = VisemeHierarchy::builtin();
  for (int l = 0; l < v.levelCount(); ++l) {
    EXPECT_EQ(v.classOf(l, Phoneme::P), v.classOf(l, Phoneme::B));  // voicing unseen
    EXPECT_EQ(v.classOf(l, Phoneme::P), v.classOf(l, Phoneme::M));  // bilabial closure
    EXPECT_EQ(v.classOf(l, Phoneme::F), v.classOf(l, Phoneme::V));
    EXPECT_NE(v.classOf(l, Phoneme::P), v.classOf(l, Phoneme::F));    // closed lips vs lip under teeth
    EXPECT_NE(v.classOf(l, Phoneme::Iy), v.classOf(l, Phoneme::Uw));  // spread vs rounded
  }
}

namespace {
void expectBad(const std::string& text, const std::string& fragment) {
  try {
    VisemeHierarchy::parse(text, "v.txt");
    ADD_FAILURE() << "accepted: " << text;
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("v.txt"), std::string::npos) << e.what();
  }
}
std::string allButOne(const char* leftOut) {
  std::string s;
  for (const auto& p : phonemeTable())
    if (p.phoneme != Phoneme::Sil && p.name != leftOut) s += " " + std::string(p.name);
  return s;
}
}  // namespace

TEST(Visemes, BadTablesAreRejectedWithTheLine) {
  expectBad("level 0 1\nA =" + allButOne("zh") + "\n", "leaves out phoneme \"zh\"");
  expectBad("level 0 2\nA =" + allButOne("zh") + " zh\n", "declares 2 classes but lists 1");
  expectBad("level 0 1\nA =" + allButOne("") + " xx\n", "\"xx\" is not a phoneme");
  expectBad("level 0 1\nA =" + allButOne("") + " p\n", "in two classes");
  expectBad("A = p\n", "before the first \"level\"");
  expectBad("level 1 1\n", "numbered 0, 1, 2");
  expectBad("", "no levels");
  expectBad("level 0 2\nA =" + allButOne("zh") + "\nZ = zh\nlevel 1 2\nA =" + allButOne("zh") + "\nB = zh sil\n",
            "silence");
  // level 1 splits a level 0 class
  std::string two = "level 0 2\nA =" + allButOne("zh").substr(0) + "\nZ = zh\n";
  expectBad(two + "level 1 2\nB = zh p\nC =" + allButOne("zh").replace(allButOne("zh").find(" p "), 3, " ") + "\n",
            "splits class");
}
