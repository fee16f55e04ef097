#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "TestSupport.h"
#include "thead/base/Text.h"
#include "thead/corpus/Coverage.h"
#include "thead/plot/Chart.h"

using namespace thead::core;
using thead::test::TempDir;

namespace {
Lexicon tinyLexicon() { return Lexicon::parseCmudict("map M AE P\nbat B AE T\npam P AE M\npa P AA\n", "tiny.dict"); }
}  // namespace

TEST(Coverage, CountsTriVisemesOfWordsAndSentences) {
  TempDir dir;
  writeTextFile(dir / "words.txt", "map\nbat\npam\npa\nzzz\n\n");
  writeTextFile(dir / "sent.txt", "Map bat.\nmap zzz bat\n");
  const auto& v = VisemeHierarchy::builtin();
  NullProgress np;
  CoverageReport r =
      computeCoverage({{"W", CorpusKind::WordList, dir / "words.txt"}, {"S", CorpusKind::Sentences, dir / "sent.txt"}},
                      tinyLexicon(), v, {}, np);
  ASSERT_EQ(r.corpora.size(), 2u);
  ASSERT_EQ(r.levels.size(), 5u);
  const auto& w = r.corpora[0];
  EXPECT_EQ(w.lines, 5u);
  EXPECT_EQ(w.unknownTokens, 1u);
  EXPECT_EQ(w.unknownSample, std::vector<std::string>{"zzz"});
  for (size_t k = 0; k < 5; ++k) {
    EXPECT_EQ(w.triVisemeTokens[k], 3u);  // map, bat, pam; "pa" is too short
    EXPECT_EQ(w.distinct[k], 2u);         // pam looks like map at every level
  }
  const auto& s = r.corpora[1];
  // "map bat": m ae p b ae t -> 4 tri-visemes across the word boundary, all distinct at level 0;
  // "map zzz bat": the unknown word cuts it into two runs of one each.
  EXPECT_EQ(s.triVisemeTokens[0], 6u);
  EXPECT_EQ(s.distinct[0], 4u);
  EXPECT_EQ(s.unknownTokens, 1u);
  EXPECT_DOUBLE_EQ(r.fractionOfPossible(0, 0), 2.0 / (25.0 * 25 * 25));
  EXPECT_DOUBLE_EQ(r.relativeToLargest(0, 0), 0.5);
  EXPECT_DOUBLE_EQ(r.relativeToLargest(1, 0), 1.0);
  std::string table = r.table();
  EXPECT_NE(table.find("L2 (n=18)"), std::string::npos);
  EXPECT_NE(table.find("W "), std::string::npos);
}

TEST(Coverage, AnUnreadableCorpusIsReportedAndTheOthersGoOn) {
  TempDir dir;
  writeTextFile(dir / "words.txt", "map\n");
  NullProgress np;
  CoverageOptions o;
  o.levels = {2};
  CoverageReport r = computeCoverage(
      {{"missing", CorpusKind::WordList, dir / "nope.txt"}, {"ok", CorpusKind::WordList, dir / "words.txt"}},
      tinyLexicon(), VisemeHierarchy::builtin(), o, np);
  ASSERT_EQ(r.corpora.size(), 2u);
  EXPECT_NE(r.corpora[0].error.find("nope.txt"), std::string::npos);
  EXPECT_EQ(r.corpora[1].distinct.at(0), 1u);
  EXPECT_NE(r.table().find("error:"), std::string::npos);
}

TEST(Coverage, OptionsAreValidated) {
  CoverageOptions o;
  o.levels = {7};
  std::string why;
  EXPECT_FALSE(o.isValid(VisemeHierarchy::builtin(), &why));
  EXPECT_NE(why.find("7"), std::string::npos);
  EXPECT_EQ(CorpusSpec::fromArgument("100K=/usr/share/dict/words", CorpusKind::WordList).name, "100K");
  EXPECT_EQ(CorpusSpec::fromArgument("/tmp/a=b/x.txt", CorpusKind::WordList).name, "x");
}

TEST(Coverage, CancelStopsEarly) {
  TempDir dir;
  std::string many;
  for (int i = 0; i < 20000; ++i) many += "map\n";
  writeTextFile(dir / "w.txt", many);
  CancellableProgress cancel;
  cancel.cancel();
  CoverageReport r = computeCoverage({{"w", CorpusKind::WordList, dir / "w.txt"}}, tinyLexicon(),
                                     VisemeHierarchy::builtin(), {}, cancel);
  EXPECT_TRUE(r.cancelled);
}

TEST(Coverage, PlotIsAPngWithOneMarkerPerCorpus) {
  TempDir dir;
  writeTextFile(dir / "words.txt", "map\nbat\n");
  writeTextFile(dir / "sent.txt", "map bat pam\n");
  NullProgress np;
  CoverageReport r =
      computeCoverage({{"W", CorpusKind::WordList, dir / "words.txt"}, {"S", CorpusKind::Sentences, dir / "sent.txt"}},
                      tinyLexicon(), VisemeHierarchy::builtin(), {}, np);
  writeCoveragePlot(r, 2, dir / "plot.png");
  cv::Mat img = cv::imread((dir / "plot.png").string());
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 900);
  EXPECT_EQ(img.rows, 600);
  // The first corpus is drawn in palette colour 0, the second in colour 1.
  for (size_t c = 0; c < 2; ++c) {
    Rgb col = paletteColor(c);
    int hits = 0;
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x) {
        auto p = img.at<cv::Vec3b>(y, x);
        hits += p[0] == col.b && p[1] == col.g && p[2] == col.r;
      }
    EXPECT_GT(hits, 40) << "marker of corpus " << c;
  }
  writeCoverageByLevelPlot(r, dir / "levels.png");
  cv::Mat levels = cv::imread((dir / "levels.png").string());
  ASSERT_FALSE(levels.empty());
  EXPECT_EQ(levels.cols, 900);
}

TEST(Coverage, AFallbackPronouncesWordsTheLexiconLacks) {
  TempDir dir;
  writeTextFile(dir / "words.txt", "map\nzzz\nqqq\n");
  CoverageOptions o;
  o.levels = {0};
  o.fallback = [](const std::string& w) {
    return w == "zzz" ? Pronunciation{Phoneme::Z, Phoneme::Iy, Phoneme::Z} : Pronunciation{};
  };
  NullProgress np;
  CoverageReport r = computeCoverage({{"W", CorpusKind::WordList, dir / "words.txt"}}, tinyLexicon(),
                                     VisemeHierarchy::builtin(), o, np);
  EXPECT_EQ(r.corpora[0].fallbackTokens, 1u);
  EXPECT_EQ(r.corpora[0].unknownTokens, 1u);
  EXPECT_EQ(r.corpora[0].distinct[0], 2u);
}
