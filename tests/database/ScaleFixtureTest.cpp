// The scale fixture (issue 30): a model grown to more frames opens, reads and searches as a model
// of that size whose copies show the source's own pictures, with features moved by at most the
// share asked; bad requests are refused and nothing is deleted that the fixture did not make.
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/database/ModelDatabase.h"
#include "thead/database/ScaleFixture.h"
#include "thead/model/GenericHead.h"
#include "thead/pipeline/TalentModel.h"
#include "thead/synthesis/UnitSelection.h"
#include "thead/talent/TalentTraining.h"

using namespace thead;
using namespace thead::core;
namespace fs = std::filesystem;

namespace {

constexpr double kPerturbation = 0.05;    // GrowModelOptions' default share of a feature's sd
constexpr double kValueQuantumMm = 0.01;  // the catalog keeps a frame's geometry to this

class ScaleFixtureTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    NullProgress np;
    createTalentModel({dir_->path() / "session", source(), buildGenericHead()},
                      TalentModelOptions::virtualTalentTruth(talentSentences(3, 2), {}), np);
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path source() { return dir_->path() / "model"; }
  static test::TempDir* dir_;
};
test::TempDir* ScaleFixtureTest::dir_ = nullptr;

}  // namespace

TEST_F(ScaleFixtureTest, AGrownModelHasTheFramesAskedForAndTheSourcesPictures) {
  const ModelDatabase src = ModelDatabase::open(source());
  const int64_t n = src.statistics().frames;
  const fs::path grown = dir_->path() / "grown";
  GrowModelOptions o;
  o.frames = n * 5 / 2;  // two whole copies and part of a third
  NullProgress np;
  const GrowModelResult r = growModel(source(), grown, o, np);
  EXPECT_GE(r.frames, o.frames);
  EXPECT_LT(r.frames, o.frames + n);  // cut at a sentence's end
  EXPECT_EQ(r.copies, 3);

  const ModelDatabase db = ModelDatabase::open(grown);
  EXPECT_TRUE(db.checkIntegrity().empty());
  const ModelStatistics s = db.statistics();
  EXPECT_EQ(s.frames, r.frames);
  EXPECT_EQ(s.sentences, r.sentences);
  // Every frame has its normalized parts' samples; the base-face crops stay the source's (a
  // studio model keeps them for minutes of its recordings).
  for (const ModelPart& p : db.parts()) EXPECT_EQ(p.samples, p.normalized ? r.frames : n) << p.name;
  EXPECT_EQ(db.sentencesWithSamples("base").size(), static_cast<size_t>(src.statistics().sentences));
  EXPECT_TRUE(db.history().empty());

  // A copied frame decodes to the source frame's picture; its features moved, but by little.
  const ModelFrame first = src.frames().front();
  const std::vector<ModelFrame> copy = db.frames(first.sentence + "~1");
  ASSERT_FALSE(copy.empty());
  const ModelFrame& twin = copy.front();
  EXPECT_EQ(twin.frame, first.frame);
  EXPECT_EQ(twin.phoneme, first.phoneme);
  for (const std::string part : {"mouth", "eye-left"}) {
    const auto a = src.sample(part, first.id), b = db.sample(part, twin.id);
    ASSERT_TRUE(a && b) << part;
    EXPECT_EQ(cv::norm(*a, *b, cv::NORM_INF), 0.0) << part;
  }
  EXPECT_FALSE(db.sample("base", twin.id));
  EXPECT_TRUE(db.sample("base", first.id));
  double sd = 0, mean = 0;
  const std::vector<ModelFrame> all = src.frames();
  for (const auto& f : all) mean += f.mouthWidthMm / all.size();
  for (const auto& f : all) sd += (f.mouthWidthMm - mean) * (f.mouthWidthMm - mean) / all.size();
  // (a copy's numbers are kept to the catalog's 0.01 mm, as the source's are)
  EXPECT_LE(std::abs(twin.mouthWidthMm - first.mouthWidthMm), kPerturbation * std::sqrt(sd) + kValueQuantumMm + 1e-9);

  // Unit selection sees the grown size: every copy a candidate.
  int64_t kept = 0;
  for (const auto& f : db.frames()) kept += f.discarded ? 0 : 1;
  const SelectionDatabase sel = SelectionDatabase::fromModel(db);
  EXPECT_EQ(static_cast<int64_t>(sel.size()), kept);
  EXPECT_GT(kept, 2 * n);
}

TEST_F(ScaleFixtureTest, GrowingAgainReplacesAGrownModelButNeverAnotherFolder) {
  NullProgress np;
  GrowModelOptions o;
  o.frames = 10;  // less than the source: the source as it is
  const fs::path grown = dir_->path() / "again";
  EXPECT_EQ(growModel(source(), grown, o, np).copies, 1);
  EXPECT_NO_THROW(growModel(source(), grown, o, np));

  const fs::path other = dir_->path() / "precious";
  fs::create_directories(other);
  std::ofstream(other / "notes.txt") << "keep me";
  EXPECT_THROW(growModel(source(), other, o, np), IoError);
  EXPECT_TRUE(fs::exists(other / "notes.txt"));
  EXPECT_THROW(growModel(source(), source(), o, np), IoError);  // the source itself is no grown model
  EXPECT_TRUE(fs::exists(source() / "model.json"));

  o.perturbation = 2;
  EXPECT_FALSE(o.isValid());
  EXPECT_THROW(growModel(source(), grown, o, np), DataError);
  EXPECT_THROW(growModel(dir_->path() / "no-model", grown, GrowModelOptions{}, np), IoError);
}
