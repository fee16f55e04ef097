// Old models (issue 30): a model of catalog version 1 (a row per sample and per frame) or 2 (a row
// per frame) is refused with a message that says how to upgrade it, `upgradeModel` converts it to
// the compact blocks of this version with every sample's index entry kept and its coefficients
// within the quantization step, every frame kept with its numbers within their quanta, an upgrade
// cut short is finished by the next, and damaged rows are refused with nothing changed. The old
// models are tests/data/models/v1-bob and v2-bob (tests/data/models/README.md).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <numeric>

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

constexpr int kLevels = 254;          // codes of a part's widest coefficient over its range in a sentence
constexpr double kPsnrStepDb = 0.01;  // PSNR kept to this

constexpr double kValueQuantum = 0.01;      // degrees and mm: a frame's numbers kept to this
constexpr double kTimeQuantum = 1e-6;       // seconds
constexpr double kPositionStep = 1. / 254;  // a segment position's

fs::path oldModel(int version = 1) {
  return test::sourceDir() / ("tests/data/models/v" + std::to_string(version) + "-bob");
}

fs::path copyOld(const test::TempDir& dir, const std::string& name, int version = 1) {
  const fs::path to = dir / name;
  fs::copy(oldModel(version), to, fs::copy_options::recursive);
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

/// A frame row of versions 1 and 2, read with SQL.
struct OldFrame {
  std::string sentence;
  int64_t frame = 0;
  double time = 0;
  std::vector<double> values;  // rx ry rz tx ty tz, width, upper, lower, opening, eye; NaN for NULL
  std::string phoneme, previous, next;
  double position = 0;
  bool centre = false, discarded = false;
  std::string reason;
};

std::map<int64_t, OldFrame> oldFrames(const fs::path& catalog) {
  std::map<int64_t, OldFrame> out;
  sqlite3* db = nullptr;
  sqlite3_open(catalog.c_str(), &db);
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(db,
                     "SELECT id, sentence, frame, time_s, rx, ry, rz, tx, ty, tz, mouth_width_mm, upper_lip_mm, "
                     "lower_lip_mm, opening_mm, eye_height_mm, phoneme, prev_phoneme, next_phoneme, segment_pos, "
                     "at_centre, discarded, reason FROM frames",
                     -1, &st, nullptr);
  auto text = [&](int c) { return std::string(reinterpret_cast<const char*>(sqlite3_column_text(st, c))); };
  while (sqlite3_step(st) == SQLITE_ROW) {
    OldFrame f;
    f.sentence = text(1), f.frame = sqlite3_column_int64(st, 2), f.time = sqlite3_column_double(st, 3);
    for (int c = 4; c <= 14; ++c)
      f.values.push_back(sqlite3_column_type(st, c) == SQLITE_NULL ? NAN : sqlite3_column_double(st, c));
    f.phoneme = text(15), f.previous = text(16), f.next = text(17), f.position = sqlite3_column_double(st, 18);
    f.centre = sqlite3_column_int(st, 19) != 0, f.discarded = sqlite3_column_int(st, 20) != 0, f.reason = text(21);
    out[sqlite3_column_int64(st, 0)] = f;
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
  // Each coefficient's range in its sentence: the quantization step of a part's coefficients is
  // the widest one's range / kLevels.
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
      double step = 0;
      for (const auto& [lo, hi] : rg) step = std::max(step, double(hi - lo) / kLevels);
      for (size_t c = 0; c < s.pca.size(); ++c) {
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

TEST(UpgradeTest, EveryFrameOfVersionsOneAndTwoIsKeptWithinItsQuanta) {
  for (int version : {1, 2}) {
    SCOPED_TRACE("version " + std::to_string(version));
    test::TempDir dir;
    const fs::path m = copyOld(dir, "old", version);
    // Two frames discarded, as a technician's scrubbing leaves them.
    runSql(m / "catalog.sqlite",
           "UPDATE frames SET discarded = 1, reason = 'laugh' WHERE id IN (SELECT id FROM frames ORDER BY id LIMIT 2 "
           "OFFSET 5)");
    const auto before = oldFrames(m / "catalog.sqlite");
    ASSERT_GT(before.size(), 10u);
    NullProgress np;
    const UpgradeModelResult r = upgradeModel(m, {}, np);
    EXPECT_EQ(r.fromVersion, version);
    EXPECT_EQ(r.frames, static_cast<int64_t>(before.size()));
    if (version == 2) EXPECT_EQ(r.samples, 63);  // its blocks (mouth and eyes, 21 frames) coded again
    const ModelDatabase db = ModelDatabase::open(m);
    const std::vector<ModelFrame> frames = db.frames();
    ASSERT_EQ(frames.size(), before.size());
    int centres = 0, discarded = 0;
    for (const ModelFrame& f : frames) {
      ASSERT_TRUE(before.count(f.id)) << f.id;
      const OldFrame& o = before.at(f.id);
      EXPECT_EQ(f.sentence, o.sentence);
      EXPECT_EQ(f.frame, o.frame);
      EXPECT_NEAR(f.time, o.time, kTimeQuantum / 2 + 1e-12);
      const double now[] = {f.pose.rotationDeg.x,   f.pose.rotationDeg.y,
                            f.pose.rotationDeg.z,   f.pose.translationMm.x,
                            f.pose.translationMm.y, f.pose.translationMm.z,
                            f.mouthWidthMm,         f.upperLipMm,
                            f.lowerLipMm,           f.openingMm,
                            f.eyeHeightMm};
      for (size_t c = 0; c < o.values.size(); ++c) {
        if (std::isnan(o.values[c])) {
          EXPECT_TRUE(std::isnan(now[c])) << "frame " << f.id << " value " << c;
        } else {
          EXPECT_NEAR(now[c], o.values[c], kValueQuantum / 2 + 1e-9) << "frame " << f.id << " value " << c;
        }
      }
      EXPECT_EQ(phonemeName(f.phoneme), o.phoneme);
      EXPECT_EQ(phonemeName(f.previous), o.previous);
      EXPECT_EQ(phonemeName(f.next), o.next);
      EXPECT_NEAR(f.segmentPosition, o.position, kPositionStep / 2 + 1e-9);
      EXPECT_EQ(f.atCentre, o.centre);
      EXPECT_EQ(f.discarded, o.discarded);
      EXPECT_EQ(f.reason, o.discarded ? o.reason : std::string());
      centres += o.centre && !o.discarded;
      discarded += o.discarded;
    }
    EXPECT_EQ(discarded, 2);
    EXPECT_EQ(db.statistics().discarded, 2);
    // The kept frames at segment centres, which the viseme distances count.
    const VisemeDistanceMatrix d = db.visemeDistanceMatrix();
    EXPECT_EQ(std::accumulate(d.samples.begin(), d.samples.end(), 0), centres);
    EXPECT_TRUE(ModelDatabase::checkCatalog(m).empty());
  }
}

TEST(UpgradeTest, ADamagedFrameBlockIsAClearErrorWhenRead) {
  test::TempDir dir;
  const fs::path m = copyOld(dir, "cut", 2);
  NullProgress np;
  upgradeModel(m, {}, np);
  for (const char* damage : {"UPDATE frame_blocks SET data = substr(data, 1, 12)",
                             "UPDATE frame_blocks SET last_id = last_id + 3", "UPDATE frame_blocks SET frames = 1"}) {
    const fs::path c = dir / "c";
    fs::remove_all(c);
    fs::copy(m, c, fs::copy_options::recursive);
    runSql(c / "catalog.sqlite", damage);
    try {
      ModelDatabase::open(c).frames();
      FAIL() << "read a damaged frame block: " << damage;
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find("frame block of sentence"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("catalog.sqlite"), std::string::npos) << e.what();
    }
  }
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
