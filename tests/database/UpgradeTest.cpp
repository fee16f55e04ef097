// Old models (issue 30): a model of catalog version 1 (a row per sample) is refused with a message
// that says how to upgrade it, `upgradeModel` converts it to the compact blocks of version 2 with
// every sample's index entry kept and its coefficients within the quantization step, an upgrade
// cut short is finished by the next, and damaged rows are refused with nothing changed. The old
// model is tests/data/models/v1-bob (tests/data/models/README.md).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sqlite3.h>

#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/database/ModelDatabase.h"
#include "thead/database/UpgradeModel.h"

using namespace thead;
using namespace thead::core;
namespace fs = std::filesystem;

namespace {

constexpr int kLevels = 254;          // codes of a quantized coefficient over its range in a sentence
constexpr double kPsnrStepDb = 0.01;  // PSNR kept to this

fs::path oldModel() { return test::sourceDir() / "tests/data/models/v1-bob"; }

fs::path copyOld(const test::TempDir& dir, const std::string& name) {
  const fs::path to = dir / name;
  fs::copy(oldModel(), to, fs::copy_options::recursive);
  return to;
}

/// Runs SQL on a catalog file (the test's own connection).
void runSql(const fs::path& catalog, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(catalog.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  EXPECT_EQ(rc, SQLITE_OK) << (err ? err : "");
  sqlite3_free(err);
  sqlite3_close(db);
}

/// A version-1 sample row, read with SQL.
struct OldSample {
  int64_t ordinal, key, offset, size;
  double psnr;
  int cropX, cropY;
  std::vector<float> pca;
  std::string sentence;
};

std::map<std::pair<std::string, int64_t>, OldSample> oldSamples(const fs::path& catalog) {
  std::map<std::pair<std::string, int64_t>, OldSample> out;
  sqlite3* db = nullptr;
  sqlite3_open(catalog.c_str(), &db);
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(db,
                     "SELECT s.part, s.frame_id, ordinal, key_ordinal, offset, size, psnr, crop_x, crop_y, pca, "
                     "f.sentence FROM samples s JOIN frames f ON f.id = s.frame_id",
                     -1, &st, nullptr);
  while (sqlite3_step(st) == SQLITE_ROW) {
    OldSample s{sqlite3_column_int64(st, 2),
                sqlite3_column_int64(st, 3),
                sqlite3_column_int64(st, 4),
                sqlite3_column_int64(st, 5),
                sqlite3_column_double(st, 6),
                sqlite3_column_int(st, 7),
                sqlite3_column_int(st, 8),
                {},
                reinterpret_cast<const char*>(sqlite3_column_text(st, 10))};
    const int bytes = sqlite3_column_bytes(st, 9);
    s.pca.resize(static_cast<size_t>(bytes) / sizeof(float));
    if (bytes) std::memcpy(s.pca.data(), sqlite3_column_blob(st, 9), s.pca.size() * sizeof(float));
    out[{reinterpret_cast<const char*>(sqlite3_column_text(st, 0)), sqlite3_column_int64(st, 1)}] = s;
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return out;
}

int manifestVersion(const fs::path& model) {
  return nlohmann::json::parse(test::readBytes(model / "model.json")).at("version").get<int>();
}

}  // namespace

TEST(UpgradeTest, AnOldModelIsRefusedWithTheCommandThatUpgradesIt) {
  test::TempDir dir;
  const fs::path m = copyOld(dir, "old");
  try {
    ModelDatabase::open(m);
    FAIL() << "opened a model of version 1";
  } catch (const DataError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("version 1"), std::string::npos) << what;
    EXPECT_NE(what.find("thead db upgrade"), std::string::npos) << what;
  }
}

TEST(UpgradeTest, AnUpgradedModelKeepsEverySamplesIndexAndItsCoefficientsWithinTheStep) {
  test::TempDir dir;
  const fs::path m = copyOld(dir, "old");
  const auto before = oldSamples(m / "catalog.sqlite");
  ASSERT_FALSE(before.empty());
  NullProgress np;
  const UpgradeModelResult r = upgradeModel(m, {}, np);
  EXPECT_TRUE(r.upgraded);
  EXPECT_EQ(r.fromVersion, 1);
  EXPECT_EQ(r.toVersion, ModelDatabase::kVersion);
  EXPECT_EQ(r.samples, static_cast<int64_t>(before.size()));
  EXPECT_GT(r.acousticFrames, 0);
  EXPECT_EQ(manifestVersion(m), ModelDatabase::kVersion);

  ModelDatabase db = ModelDatabase::open(m);
  // Each coefficient's range in its sentence: the quantization step is range / kLevels.
  std::map<std::pair<std::string, std::string>, std::vector<std::pair<float, float>>> ranges;
  for (const auto& [key, s] : before) {
    auto& rg = ranges[{key.first, s.sentence}];
    rg.resize(s.pca.size(), {INFINITY, -INFINITY});
    for (size_t c = 0; c < s.pca.size(); ++c)
      rg[c] = {std::min(rg[c].first, s.pca[c]), std::max(rg[c].second, s.pca[c])};
  }
  for (const auto& part : db.parts()) {
    const LabelledFeatures f = db.labelledFeatures(part.name);
    std::map<int64_t, size_t> row;
    for (size_t i = 0; i < f.frameIds.size(); ++i) row[f.frameIds[i]] = i;
    for (const auto& [key, s] : before) {
      if (key.first != part.name) continue;
      EXPECT_NEAR(db.samplePsnr(part.name, key.second), s.psnr, kPsnrStepDb / 2 + 1e-4);
      const auto img = db.sample(part.name, key.second);
      ASSERT_TRUE(img.has_value()) << part.name << " frame " << key.second;
      EXPECT_EQ(img->cols, part.view.width);
      if (!part.normalized) {
        ASSERT_TRUE(db.sampleOrigin(part.name, key.second));
        EXPECT_EQ(db.sampleOrigin(part.name, key.second)->x, s.cropX);
        EXPECT_EQ(db.sampleOrigin(part.name, key.second)->y, s.cropY);
      }
      auto it = row.find(key.second);
      if (it == row.end()) continue;  // a discarded frame has no features row
      const auto& rg = ranges[{part.name, s.sentence}];
      for (size_t c = 0; c < s.pca.size(); ++c) {
        const double step = (rg[c].second - rg[c].first) / kLevels;
        EXPECT_NEAR(f.rows[it->second][4 + c], s.pca[c], step / 2 + 1e-4 * std::abs(s.pca[c]) + 1e-6)
            << part.name << " frame " << key.second << " coefficient " << c;
      }
    }
  }
  // The upgraded model edits as a new one does.
  const auto frames = db.frames();
  ASSERT_FALSE(frames.empty());
  db.discard(frames.front().sentence, {frames.front().frame, frames.front().frame + 2}, "test");
  db.undo();
  EXPECT_TRUE(ModelDatabase::checkCatalog(m).empty());

  const UpgradeModelResult again = upgradeModel(m, {}, np);
  EXPECT_FALSE(again.upgraded);
}

TEST(UpgradeTest, AnUpgradeCutShortBeforeTheManifestIsFinishedByTheNext) {
  test::TempDir dir;
  const fs::path m = copyOld(dir, "old");
  const std::string oldManifest = test::readBytes(m / "model.json");
  NullProgress np;
  upgradeModel(m, {}, np);
  test::writeBytes(m / "model.json", oldManifest);  // as if killed after the catalog's commit
  try {
    ModelDatabase::open(m);
    FAIL() << "opened a model whose manifest and catalog disagree";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("thead db upgrade"), std::string::npos) << e.what();
  }
  const UpgradeModelResult r = upgradeModel(m, {}, np);
  EXPECT_TRUE(r.upgraded);
  EXPECT_EQ(r.samples, 0);  // the catalog was converted already
  EXPECT_NO_THROW(ModelDatabase::open(m));
}

TEST(UpgradeTest, DamagedOrNewerModelsAreRefusedAndLeftAsTheyWere) {
  test::TempDir dir;
  NullProgress np;
  {
    const fs::path m = copyOld(dir, "gap");
    runSql(m / "catalog.sqlite", "UPDATE samples SET offset = offset + 7 WHERE part = 'mouth' AND ordinal = 3");
    const std::string catalog = test::readBytes(m / "catalog.sqlite");
    try {
      upgradeModel(m, {}, np);
      FAIL() << "upgraded a catalog whose samples overlap";
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find("mouth"), std::string::npos) << e.what();
    }
    EXPECT_EQ(manifestVersion(m), 1);
    EXPECT_EQ(oldSamples(m / "catalog.sqlite").size(), oldSamples(oldModel() / "catalog.sqlite").size());
  }
  {
    const fs::path m = copyOld(dir, "newer");
    auto j = nlohmann::json::parse(test::readBytes(m / "model.json"));
    j["version"] = ModelDatabase::kVersion + 1;
    test::writeBytes(m / "model.json", j.dump());
    try {
      upgradeModel(m, {}, np);
      FAIL() << "upgraded a newer model";
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find("newer"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(upgradeModel(dir / "nothing", {}, np), IoError);
}

TEST(UpgradeTest, ADamagedSampleBlockIsAClearErrorWhenRead) {
  test::TempDir dir;
  const fs::path m = copyOld(dir, "cut");
  NullProgress np;
  upgradeModel(m, {}, np);
  runSql(m / "catalog.sqlite", "UPDATE sample_blocks SET data = substr(data, 1, 20) WHERE part = 'mouth'");
  ModelDatabase db = ModelDatabase::open(m);
  try {
    db.sample("mouth", db.frames().front().id);
    FAIL() << "read a cut sample block";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("sample block of \"mouth\""), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("catalog.sqlite"), std::string::npos) << e.what();
  }
  EXPECT_THROW(db.labelledFeatures("mouth"), DataError);
}
