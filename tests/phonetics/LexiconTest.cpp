#include <gtest/gtest.h>

#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/phonetics/Lexicon.h"

using namespace thead::core;
using P = Phoneme;

namespace {
const Lexicon& cmudict() {
  static const Lexicon lex = Lexicon::loadCmudict(Lexicon::defaultCmudictPath());
  return lex;
}
bool haveCmudict() { return std::filesystem::exists(Lexicon::defaultCmudictPath()); }
#define REQUIRE_CMUDICT() \
  if (!haveCmudict()) GTEST_SKIP() << "CMUdict (pocketsphinx-en-us) is not installed"
}  // namespace

TEST(Lexicon, LoadsCmudictInTheThesisAlphabet) {
  REQUIRE_CMUDICT();
  const Lexicon& lex = cmudict();
  EXPECT_GT(lex.wordCount(), 120000u);
  const auto* boy = lex.find("boy");
  ASSERT_NE(boy, nullptr);
  EXPECT_EQ(boy->front(), (Pronunciation{P::B, P::Ao, P::Y}));  // §2.4.2's example
  const auto* the = lex.find("THE");
  ASSERT_NE(the, nullptr);
  EXPECT_EQ(the->size(), 2u);  // the(2) is an alternate
  const auto* bird = lex.find("bird");
  ASSERT_NE(bird, nullptr);
  EXPECT_EQ(bird->front(), (Pronunciation{P::B, P::Ax, P::R, P::D}));
  EXPECT_NE(lex.find("'bout"), nullptr);
}

TEST(Lexicon, TranscribesTextAndReportsUnknownWords) {
  REQUIRE_CMUDICT();
  Transcription t = transcribe(cmudict(), "The Duke\xE2\x80\x99s job, in Z\xC3\xBCrich -- blorptastic!");
  EXPECT_EQ(t.words,
            (std::vector<std::string>{"The", "Duke\xE2\x80\x99s", "job", "in", "Z\xC3\xBCrich", "blorptastic"}));
  EXPECT_EQ(t.unknownWords, (std::vector<std::string>{"Z\xC3\xBCrich", "blorptastic"}));
  EXPECT_FALSE(t.pronunciations[1].empty());    // possessive of a known word
  EXPECT_EQ(t.pronunciations[1].back(), P::S);  // duke's: d uw k s
  EXPECT_TRUE(t.pronunciations[4].empty());
  EXPECT_EQ(t.phonemes().size(), 2u + 4u + 3u + 2u);
}

TEST(Lexicon, HyphenatedWordsArePieced) {
  REQUIRE_CMUDICT();
  Transcription t = transcribe(cmudict(), "a blue-green zebrafish-dog");
  EXPECT_TRUE(t.unknownWords.empty() || t.unknownWords == std::vector<std::string>{"zebrafish-dog"});
  EXPECT_FALSE(t.pronunciations[1].empty());
}

TEST(Lexicon, EmptyAndPunctuationOnlyText) {
  Lexicon lex;
  EXPECT_TRUE(transcribe(lex, "").words.empty());
  EXPECT_TRUE(transcribe(lex, " ... !? \xE2\x80\x94 ").words.empty());
}

TEST(Lexicon, TokenizerKeepsInnerApostrophesAndHyphens) {
  EXPECT_EQ(tokenizeWords("don't 'quoted' well-known -dash- 3rd"),
            (std::vector<std::string>{"don't", "quoted", "well-known", "dash", "3rd"}));
  EXPECT_EQ(normalizeWord("Don\xE2\x80\x99T"), "don't");
}

TEST(Lexicon, MalformedDictionaryNamesTheLine) {
  try {
    Lexicon::parseCmudict("hello HH AH L OW\nworld W ER L D\nbad B XX D\n", "d.dict");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_EQ(e.context().line, 3);
    EXPECT_NE(std::string(e.what()).find("XX"), std::string::npos);
  }
  EXPECT_THROW(Lexicon::parseCmudict("lonely\n", "d.dict"), DataError);
  EXPECT_THROW(Lexicon::loadCmudict("/nonexistent.dict"), IoError);
  Lexicon lex = Lexicon::parseCmudict(";;; comment\nhello HH AH0 L OW1 # note\nhello(2) HH EH L OW\n", "d.dict");
  ASSERT_NE(lex.find("Hello"), nullptr);
  EXPECT_EQ(lex.find("hello")->size(), 2u);
  EXPECT_EQ(lex.find("hello")->front().at(1), P::Ax);
}
