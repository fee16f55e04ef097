#include "thead/database/UpgradeModel.h"

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "Catalog.h"
#include "Manifest.h"
#include "SampleBlocks.h"
#include "Sqlite.h"
#include "thead/base/Error.h"
#include "thead/base/JsonFields.h"
#include "thead/base/Text.h"
#include "thead/database/ModelDatabase.h"

namespace thead::core {

namespace fs = std::filesystem;

namespace {

struct Versions {
  int manifest = 0, catalog = 0;
};

Versions readVersions(const fs::path& model, sql::Database& db) {
  const fs::path manifest = model / ModelDatabase::kManifestName;
  Versions v;
  const nlohmann::json j = readManifestJson(manifest);  // (the field readers take nlohmann::json)
  if (!jsonFormatIs(j, "thead-model")) throw DataError("not a talent model manifest", ErrorContext::inFile(manifest));
  v.manifest = jsonWholeOr<int>(j, "version", 0);
  auto q = db.prepare("SELECT value FROM meta WHERE key = 'version'");
  if (!q.step()) throw DataError("the catalog names no version", ErrorContext::inFile(db.path()));
  try {
    v.catalog = std::stoi(q.text(0));
  } catch (const std::exception&) {
    throw DataError("the catalog's version \"" + q.text(0) + "\" is not a number", ErrorContext::inFile(db.path()));
  }
  for (int x : {v.manifest, v.catalog})
    if (x > ModelDatabase::kVersion)
      throw DataError("the model is of version " + std::to_string(x) + ", newer than this program's (" +
                          std::to_string(ModelDatabase::kVersion) + "): use a newer thead",
                      ErrorContext::inFile(model));
  if (v.manifest < 1 || v.catalog < 1)
    throw DataError("the model names no version it was written in", ErrorContext::inFile(model));
  return v;
}

bool hasTable(sql::Database& db, const char* name) {
  auto q = db.prepare("SELECT 1 FROM sqlite_schema WHERE type = 'table' AND name = ?");
  q.bind(1, name);
  return q.step();
}

/// Version 1's sample rows as blocks: a part's rows by ordinal, cut where the sentence changes.
void convertSamples(sql::Database& db, UpgradeModelResult& r) {
  db.exec(
      "CREATE TABLE sample_blocks(part TEXT NOT NULL, sentence TEXT NOT NULL REFERENCES sentences(id), first_frame "
      "INTEGER NOT NULL, last_frame INTEGER NOT NULL, first_ordinal INTEGER NOT NULL, first_offset INTEGER NOT NULL, "
      "samples INTEGER NOT NULL, data BLOB NOT NULL, PRIMARY KEY(part, sentence));"
      "CREATE INDEX sample_blocks_by_frame ON sample_blocks(part, first_frame);");
  std::vector<std::pair<std::string, bool>> parts;  // name, a crop of the frame
  {
    auto q = db.prepare("SELECT name, normalized FROM parts ORDER BY rowid");
    while (q.step()) parts.emplace_back(q.text(0), q.integer(1) == 0);
  }
  auto q = db.prepare(
      "SELECT s.frame_id, s.ordinal, s.key_ordinal, s.offset, s.size, s.psnr, s.crop_x, s.crop_y, s.pca, f.sentence "
      "FROM samples s JOIN frames f ON f.id = s.frame_id WHERE s.part = ? ORDER BY s.ordinal");
  for (const auto& named : parts) {
    const std::string& part = named.first;  // (not a structured binding: the lambda below takes it)
    const bool crops = named.second;
    std::vector<catalog::SampleRow> rows;
    std::string sentence;
    auto flush = [&] {
      if (rows.empty()) return;
      try {
        catalog::writeSampleBlock(db, part, sentence, rows, crops);
      } catch (const std::logic_error&) {
        throw DataError("the samples of \"" + part + "\" in sentence " + sentence +
                            " do not follow each other in the archive (damaged catalog?)",
                        ErrorContext::inFile(db.path()));
      }
      r.samples += static_cast<int64_t>(rows.size());
      ++r.blocks;
      rows.clear();
    };
    q.bind(1, part);
    while (q.step()) {
      if (q.text(9) != sentence) flush(), sentence = q.text(9);
      catalog::SampleRow s;
      s.frameId = q.integer(0), s.ordinal = q.integer(1), s.keyOrdinal = q.integer(2);
      s.offset = q.integer(3), s.size = q.integer(4), s.psnr = static_cast<float>(q.real(5));
      s.cropX = static_cast<int>(q.integer(6)), s.cropY = static_cast<int>(q.integer(7));
      s.pca = q.floats(8);
      rows.push_back(std::move(s));
    }
    flush();
    q.reset();
  }
  db.exec("DROP TABLE samples");
}

/// Version 1's cepstra rows as a block per sentence.
void convertAcoustics(sql::Database& db, UpgradeModelResult& r) {
  db.exec(
      "CREATE TABLE acoustic_blocks(sentence TEXT PRIMARY KEY REFERENCES sentences(id), first_frame INTEGER NOT "
      "NULL, data BLOB NOT NULL)");
  if (!hasTable(db, "acoustics")) return;
  auto q = db.prepare(
      "SELECT a.frame_id, a.cepstra, f.sentence FROM acoustics a JOIN frames f ON f.id = a.frame_id ORDER BY "
      "f.sentence, a.frame_id");
  std::vector<int64_t> ids;
  std::vector<std::vector<float>> vectors;
  std::string sentence;
  auto flush = [&] {
    if (ids.empty()) return;
    try {
      catalog::writeAcousticBlock(db, sentence, ids, vectors);
    } catch (const std::logic_error&) {
      throw DataError("the cepstra of sentence " + sentence + " differ in length (damaged catalog?)",
                      ErrorContext::inFile(db.path()));
    }
    r.acousticFrames += static_cast<int64_t>(ids.size());
    ids.clear(), vectors.clear();
  };
  while (q.step()) {
    if (q.text(2) != sentence) flush(), sentence = q.text(2);
    ids.push_back(q.integer(0));
    vectors.push_back(q.floats(1));
  }
  flush();
  db.exec("DROP TABLE acoustics");
}

void writeManifestVersion(const fs::path& model) {
  const fs::path manifest = model / ModelDatabase::kManifestName;
  nlohmann::ordered_json j = readManifestJson(manifest);
  j["version"] = ModelDatabase::kVersion;
  writeTextFile(manifest, j.dump(2) + "\n");
}

int64_t fileBytes(const fs::path& p) {
  std::error_code ec;
  const auto n = fs::file_size(p, ec);
  return ec ? 0 : static_cast<int64_t>(n);
}

}  // namespace

UpgradeModelResult upgradeModel(const fs::path& model, const UpgradeModelOptions& options, ProgressSink& progress) {
  if (!options.isValid()) throw DataError("upgradeModel: invalid options");
  const fs::path cat = model / ModelDatabase::kCatalogName;
  if (!fs::exists(cat)) throw IoError("the model has no catalog", ErrorContext::inFile(cat));
  UpgradeModelResult r;
  r.toVersion = ModelDatabase::kVersion;
  r.catalogBytesBefore = r.catalogBytesAfter = fileBytes(cat);
  sql::Database db(cat, false);
  const Versions v = readVersions(model, db);
  r.fromVersion = std::min(v.manifest, v.catalog);
  if (v.catalog < ModelDatabase::kVersion) {
    if (progress.cancelRequested()) return r.cancelled = true, r;
    progress.report(0.05, "converting the sample rows");
    sql::Transaction t(db);
    if (!hasTable(db, "samples"))
      throw DataError("the catalog of version 1 has no samples table", ErrorContext::inFile(cat));
    convertSamples(db, r);
    progress.report(0.5, "converting the cepstra");
    convertAcoustics(db, r);
    db.exec("DROP TABLE IF EXISTS viseme_lookup");  // computed from the frames now
    progress.report(0.6, "recomputing the weights and distances from the converted features");
    catalog::recomputeDerived(db);
    db.exec("UPDATE meta SET value = '" + std::to_string(ModelDatabase::kVersion) + "' WHERE key = 'version'");
    t.commit();
    r.upgraded = true;
    if (options.compact) {
      progress.report(0.8, "compacting the catalog");
      db.exec("VACUUM");
    }
    db.exec("PRAGMA wal_checkpoint(TRUNCATE)");
  }
  if (v.manifest < ModelDatabase::kVersion) {
    writeManifestVersion(model);  // after the catalog: an interrupted run is finished by the next
    r.upgraded = true;
  }
  r.catalogBytesAfter = fileBytes(cat);
  progress.report(1, r.upgraded ? "upgraded" : "already of this version");
  return r;
}

}  // namespace thead::core
