// Scrubbing edits update the derived tables (feature weights, viseme distances, the lookup) from
// the frames they change only (issue 30): the result is what the same statistics over the whole
// model give, an undo gives back what was there, and a catalog without the statistics, or one
// whose weights another program rewrote, is recomputed in full.
#include <algorithm>
#include <array>
#include <cmath>
#include <set>

#include <gtest/gtest.h>
#include <sqlite3.h>

#include "TestSupport.h"
#include "thead/database/ModelDatabase.h"
#include "thead/database/ScaleFixture.h"
#include "thead/model/GenericHead.h"
#include "thead/phonetics/VisemeHierarchy.h"
#include "thead/pipeline/TalentModel.h"
#include "thead/talent/RecordTalent.h"

using namespace thead;
using namespace thead::core;
namespace fs = std::filesystem;

namespace {

constexpr double kWeightTolerance = 1e-9;    // sums kept in double: rounding only
constexpr double kDistanceTolerance = 1e-6;  // float distances

class DerivedUpdateTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    NullProgress np;
    createTalentModel({dir_->path() / "session", dir_->path() / "built", buildGenericHead()},
                      TalentModelOptions::virtualTalentTruth(talentSentences(4, 3), {}), np);
    GrowModelOptions o;  // a few copies: edits among many frames, as on a real model
    o.frames = 3 * ModelDatabase::open(dir_->path() / "built").statistics().frames;
    growModel(dir_->path() / "built", source(), o, np);
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path source() { return dir_->path() / "grown"; }
  /// A fresh copy of the model to edit.
  fs::path copy(const std::string& name) {
    const fs::path to = dir_->path() / name;
    fs::remove_all(to);
    fs::copy(source(), to, fs::copy_options::recursive);
    return to;
  }
  static void sql(const fs::path& model, const char* statement) {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open((model / ModelDatabase::kCatalogName).c_str(), &db), SQLITE_OK);
    char* error = nullptr;
    EXPECT_EQ(sqlite3_exec(db, statement, nullptr, nullptr, &error), SQLITE_OK) << (error ? error : "");
    sqlite3_free(error);
    sqlite3_close(db);
  }
  static test::TempDir* dir_;
};
test::TempDir* DerivedUpdateTest::dir_ = nullptr;

/// The lookup: every viseme class's candidates.
std::map<std::string, std::set<int64_t>> lookup(const ModelDatabase& db) {
  std::map<std::string, std::set<int64_t>> out;
  const VisemeHierarchy& vh = VisemeHierarchy::builtin();
  const int level = std::clamp(db.statistics().visemeLevel, 0, vh.levelCount() - 1);
  for (int p = 0; p < kPhonemeCount; ++p) {
    const Phoneme ph = static_cast<Phoneme>(p);
    for (int64_t id : db.candidates(ph)) out[std::string(vh.className(level, ph))].insert(id);
  }
  return out;
}

void expectSameDerived(const ModelDatabase& a, const std::vector<FeatureDiscrimination>& w,
                       const VisemeDistanceMatrix& m, const char* what) {
  const auto wa = a.featureWeights();
  ASSERT_EQ(wa.size(), w.size()) << what;
  for (size_t i = 0; i < w.size(); ++i) {
    EXPECT_NEAR(wa[i].weight, w[i].weight, kWeightTolerance) << what << " " << w[i].name;
    EXPECT_NEAR(wa[i].mean, w[i].mean, kWeightTolerance) << what << " " << w[i].name;
    EXPECT_NEAR(wa[i].stddev, w[i].stddev, kWeightTolerance) << what << " " << w[i].name;
  }
  const VisemeDistanceMatrix ma = a.visemeDistanceMatrix();
  for (int x = 0; x < kPhonemeCount; ++x)
    for (int y = 0; y < kPhonemeCount; ++y) ASSERT_NEAR(ma.d[x][y], m.d[x][y], kDistanceTolerance) << what;
}

/// What the statistics over the whole model give now, with the histogram ranges of `ranges`.
std::pair<std::vector<FeatureDiscrimination>, VisemeDistanceMatrix> overWholeModel(const ModelDatabase& db,
                                                                                   const LabelledFeatures& ranges) {
  const LabelledFeatures now = db.labelledFeatures();
  FeatureStatistics st = FeatureStatistics::compute(ranges);
  for (auto& f : st.features) f.n = f.sum = f.sumSq = 0, std::fill(f.counts.begin(), f.counts.end(), 0);
  for (size_t i = 0; i < now.rows.size(); ++i) st.add(now.rows[i], now.phonemes[i], +1);
  const auto w = st.discrimination();
  return {w, visemeDistances(now, w)};
}

}  // namespace

TEST_F(DerivedUpdateTest, EditsGiveWhatTheWholeModelsStatisticsGiveAndUndoGivesBackTheState) {
  const fs::path m = copy("edits");
  ModelDatabase db = ModelDatabase::open(m);
  const LabelledFeatures built = db.labelledFeatures();  // the ranges stay the build's
  const auto w0 = db.featureWeights();
  const auto m0 = db.visemeDistanceMatrix();
  const auto l0 = lookup(db);
  // The build's tables are a full computation: the same as the whole model's statistics now.
  {
    const auto [w, d] = overWholeModel(db, built);
    expectSameDerived(db, w, d, "as built");
  }
  const std::vector<ModelSentence> sentences = db.sentences();
  const std::string s0 = sentences.front().id, s1 = sentences.at(5).id;
  db.discard(s0, FrameRange{3, 20}, "test");
  db.discard(s1, FrameRange{0, 40}, "test");
  db.restore(s1, FrameRange{10, 15});
  const auto segs = db.segments(s0);
  ASSERT_GE(segs.size(), 4u);
  const double t = 0.5 * (segs[1].second.begin.count() + segs[2].second.end.count());
  db.moveBoundary(s0, 1, Seconds(t));
  db.moveBoundaries(
      {{s1, 2, Seconds(0.5 * (db.segments(s1)[2].second.begin.count() + db.segments(s1)[3].second.end.count()))}},
      "batch");
  {
    const auto [w, d] = overWholeModel(db, built);
    expectSameDerived(db, w, d, "after five edits");
    // The lookup: the kept frames, each in its phoneme's class.
    std::map<std::string, std::set<int64_t>> expected;
    const VisemeHierarchy& vh = VisemeHierarchy::builtin();
    const int level = std::clamp(db.statistics().visemeLevel, 0, vh.levelCount() - 1);
    for (const ModelFrame& f : db.frames())
      if (!f.discarded) expected[std::string(vh.className(level, f.phoneme))].insert(f.id);
    EXPECT_EQ(lookup(db), expected);
    EXPECT_NE(lookup(db), l0);
  }
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(db.undo());
  expectSameDerived(db, w0, m0, "after undoing them");
  EXPECT_EQ(lookup(db), l0);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(db.redo());
  const auto [w, d] = overWholeModel(db, built);
  expectSameDerived(db, w, d, "after redoing them");
}

TEST_F(DerivedUpdateTest, ACatalogWithoutTheStatisticsOrRewrittenElsewhereIsRecomputedInFull) {
  for (const char* how : {"DROP TABLE feature_statistics; DROP TABLE centre_medians;", "DELETE FROM feature_weights"}) {
    const fs::path m = copy("old");
    sql(m, how);
    ModelDatabase db = ModelDatabase::open(m);
    db.discard(db.sentences().front().id, FrameRange{0, 12}, "test");
    // A full recompute: the ranges of the frames kept now.
    const auto w = featureDiscrimination(db.labelledFeatures());
    expectSameDerived(db, w, visemeDistances(db.labelledFeatures(), w), how);
    const LabelledFeatures atRecompute = db.labelledFeatures();
    db.undo();  // and from then on incremental, over the ranges of that recompute
    const auto [w2, d2] = overWholeModel(db, atRecompute);
    expectSameDerived(db, w2, d2, "an undo after it");
    EXPECT_TRUE(db.checkIntegrity().empty());
  }
}

TEST_F(DerivedUpdateTest, APhonemeWithMoreCentreFramesThanTheMediansTakeIsUpdatedAsAWholeComputationWouldBe) {
  // Grown until its commonest phoneme has more centre frames than its medians take, so that the
  // edits hit both frames among the chosen few and frames beyond them.
  const fs::path built0 = dir_->path() / "built";  // (a grown model is not grown again)
  const ModelDatabase small = ModelDatabase::open(built0);
  const LabelledFeatures f = small.labelledFeatures();
  std::array<int, kPhonemeCount> centres{};
  for (size_t i = 0; i < f.rows.size(); ++i) centres[index(f.phonemes[i])] += f.atCentre[i] ? 1 : 0;
  const int most = *std::max_element(centres.begin(), centres.end());
  ASSERT_GT(most, 0);
  GrowModelOptions o;
  o.frames = small.statistics().frames * ((2 * kMaxCentreFrames) / most + 1);
  const fs::path m = dir_->path() / "many";
  NullProgress np;
  growModel(built0, m, o, np);
  ModelDatabase db = ModelDatabase::open(m);
  const LabelledFeatures built = db.labelledFeatures();
  int capped = 0;
  for (int p = 0; p < kPhonemeCount; ++p) capped += centreMedians(built).samples[p] == kMaxCentreFrames ? 1 : 0;
  ASSERT_GT(capped, 0) << "no phoneme has more centre frames than the medians take";
  const auto w0 = db.featureWeights();
  const auto m0 = db.visemeDistanceMatrix();
  const std::vector<ModelSentence> sentences = db.sentences();
  // Discard whole sentences here and there, so that some of the chosen centre frames go.
  for (size_t k = 0; k < sentences.size(); k += sentences.size() / 9)
    db.discard(sentences[k].id, FrameRange{0, sentences[k].frames}, "test");
  db.restore(sentences.front().id, FrameRange{0, sentences.front().frames / 2});
  {
    const auto [w, d] = overWholeModel(db, built);
    expectSameDerived(db, w, d, "after the discards");
  }
  while (db.undo()) {
  }
  expectSameDerived(db, w0, m0, "after undoing them");
}

TEST_F(DerivedUpdateTest, AConnectionsLaterEditsUseNoneOfTheRowsItKeptWhenAnotherProgramChangedThem) {
  // A connection keeps the chosen centre rows between its edits. Another program's edits, and
  // its rewriting of the frames' measures (here a sentence takes the frame and mouth blocks of
  // its copy: the same labels, the copy's perturbed values), must not leave it using them.
  const fs::path m = copy("two");
  ModelDatabase a = ModelDatabase::open(m);
  const std::vector<ModelSentence> sentences = a.sentences();
  std::string x, y;  // two copies of one sentence
  for (size_t i = 0; i < sentences.size() && y.empty(); ++i)
    for (size_t j = i + 1; j < sentences.size() && y.empty(); ++j)
      if (sentences[i].transcript == sentences[j].transcript && sentences[i].frames == sentences[j].frames)
        x = sentences[i].id, y = sentences[j].id;
  ASSERT_FALSE(y.empty()) << "no sentence with a copy";
  for (const ModelSentence& s : sentences) a.discard(s.id, FrameRange{10, 40}, "a");  // most phonemes' rows kept
  // The other program rewrites the samples and, as a rebuild or an upgrade does, the derived
  // tables in full (its first edit of a catalog whose weights were rewritten).
  sql(m, ("UPDATE sample_blocks SET data = (SELECT data FROM sample_blocks WHERE part = 'mouth' AND sentence = '" + y +
          "') WHERE part = 'mouth' AND sentence = '" + x +
          "'; UPDATE frame_blocks SET data = (SELECT data FROM frame_blocks WHERE sentence = '" + y +
          "') WHERE sentence = '" + x + "'; DELETE FROM feature_weights;")
             .c_str());
  {
    ModelDatabase b = ModelDatabase::open(m);
    b.discard(sentences.back().id, FrameRange{5, 9}, "b");
  }
  const LabelledFeatures recomputed = a.labelledFeatures();  // (the ranges of b's full recompute)
  for (const ModelSentence& s : sentences) a.restore(s.id, FrameRange{10, 40});
  const auto [w, d] = overWholeModel(a, recomputed);
  expectSameDerived(a, w, d, "after another program's changes");
}

TEST(CentreMedians, APhonemeWithManyCentreFramesTakesTheSameFewEveryTime) {
  LabelledFeatures data;
  data.names = {"x"};
  for (int i = 0; i < 3 * kMaxCentreFrames; ++i) {
    data.rows.push_back({static_cast<float>(i)});
    data.phonemes.push_back(Phoneme::Aa);
    data.atCentre.push_back(1);
    data.frameIds.push_back(1000 + i);
  }
  const CentreMedians m = centreMedians(data);
  EXPECT_EQ(m.samples[index(Phoneme::Aa)], kMaxCentreFrames);
  // The median of the rows with the smallest hashes, whatever order the rows come in.
  std::vector<std::pair<uint64_t, float>> byHash;
  for (size_t i = 0; i < data.rows.size(); ++i) byHash.emplace_back(centreHash(data.frameIds[i]), data.rows[i][0]);
  std::sort(byHash.begin(), byHash.end());
  std::vector<float> chosen;
  for (int i = 0; i < kMaxCentreFrames; ++i) chosen.push_back(byHash[i].second);
  std::sort(chosen.begin(), chosen.end());
  EXPECT_EQ(m.median[index(Phoneme::Aa)][0], chosen[chosen.size() / 2]);
  std::reverse(data.rows.begin(), data.rows.end());
  std::reverse(data.frameIds.begin(), data.frameIds.end());
  EXPECT_EQ(centreMedians(data).median[index(Phoneme::Aa)][0], chosen[chosen.size() / 2]);
  // Few frames: all of them.
  data.rows.resize(7), data.phonemes.resize(7), data.atCentre.resize(7), data.frameIds.resize(7);
  EXPECT_EQ(centreMedians(data).samples[index(Phoneme::Aa)], 7);
}
