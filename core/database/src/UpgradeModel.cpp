#include "thead/database/UpgradeModel.h"

#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "Catalog.h"
#include "FrameBlocks.h"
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

/// Version 2's sample and acoustic blocks (their first formats) written again in this version's.
void recodeBlocks(sql::Database& db, UpgradeModelResult& r) {
  std::vector<std::pair<std::string, bool>> parts;  // name, a crop of the frame
  {
    auto q = db.prepare("SELECT name, normalized FROM parts ORDER BY rowid");
    while (q.step()) parts.emplace_back(q.text(0), q.integer(1) == 0);
  }
  for (const auto& [part, crops] : parts)
    for (const catalog::BlockRead& b : catalog::readSampleBlocks(db, part, true)) {
      catalog::writeSampleBlock(db, part, b.sentence, b.rows, crops);
      r.samples += static_cast<int64_t>(b.rows.size());
      ++r.blocks;
    }
  std::vector<std::pair<std::string, int64_t>> blocks;
  {
    auto q = db.prepare("SELECT sentence, first_frame FROM acoustic_blocks");
    while (q.step()) blocks.emplace_back(q.text(0), q.integer(1));
  }
  auto q = db.prepare("SELECT data FROM acoustic_blocks WHERE sentence = ?");
  for (const auto& [sentence, first] : blocks) {
    q.bind(1, sentence);
    q.step();
    int bytes = 0;
    const void* data = q.blob(0, &bytes);
    std::vector<int64_t> ids;
    std::vector<std::vector<float>> vectors;
    catalog::decodeAcoustics(data, static_cast<size_t>(bytes), first, ids, vectors, db.path(),
                             "acoustic block of sentence " + sentence);
    q.reset();
    catalog::writeAcousticBlock(db, sentence, ids, vectors);
    r.acousticFrames += static_cast<int64_t>(ids.size());
  }
}

/// The frame rows of versions 1 and 2 as a block per sentence, their discards and centre frames
/// as rows of their own tables.
void convertFrames(sql::Database& db, UpgradeModelResult& r) {
  db.exec(catalog::kFrameTables);
  auto q = db.prepare(
      "SELECT f.id, f.sentence, f.frame, f.time_s, f.rx, f.ry, f.rz, f.tx, f.ty, f.tz, f.mouth_width_mm, "
      "f.upper_lip_mm, f.lower_lip_mm, f.opening_mm, f.eye_height_mm, f.confidence, f.phoneme, f.prev_phoneme, "
      "f.next_phoneme, f.segment_pos, f.at_centre, f.discarded, f.reason FROM frames f ORDER BY f.sentence, f.id");
  auto discard = db.prepare("INSERT INTO discards(id, reason) VALUES (?, ?)");
  std::vector<catalog::FrameRow> rows;
  std::string sentence;
  auto flush = [&] {
    if (rows.empty()) return;
    try {
      catalog::writeFrameBlock(db, sentence, rows);
    } catch (const std::logic_error&) {
      throw DataError("the frames of sentence " + sentence + " are out of order (damaged catalog?)",
                      ErrorContext::inFile(db.path()));
    }
    r.frames += static_cast<int64_t>(rows.size());
    rows.clear();
  };
  auto ph = [](const std::string& n) { return phonemeFromName(n).value_or(Phoneme::Sil); };
  while (q.step()) {
    if (q.text(1) != sentence) flush(), sentence = q.text(1);
    catalog::FrameRow f;
    f.id = q.integer(0), f.frame = q.integer(2);
    f.time = q.isNull(3) ? NAN : q.real(3);
    for (int c = 0; c < catalog::kFrameValueCount; ++c) f.values[c] = q.isNull(4 + c) ? NAN : q.real(4 + c);
    f.phoneme = ph(q.text(16)), f.previous = ph(q.text(17)), f.next = ph(q.text(18));
    f.segmentPosition = q.isNull(19) ? NAN : q.real(19);
    f.atCentre = q.integer(20) != 0;
    if (q.integer(21) != 0) discard.bind(1, f.id).bind(2, q.text(22)).run();
    rows.push_back(f);
  }
  flush();
  // The blocks are found by their first id: one sentence's ids may not fall among another's.
  auto overlap = db.prepare(
      "SELECT a.sentence, b.sentence FROM frame_blocks a JOIN frame_blocks b ON b.first_id > a.first_id AND "
      "b.first_id <= a.last_id LIMIT 1");
  if (overlap.step())
    throw DataError("the frame ids of sentences " + overlap.text(0) + " and " + overlap.text(1) +
                        " are interleaved: this catalog was not written by thead",
                    ErrorContext::inFile(db.path()));
  db.exec("DROP TABLE frames");
}

/// The segments of versions 1 and 2 as a table without rowids (its rows kept once, in their key's
/// order, instead of a table and an index of the same), their times in whole microseconds.
void convertSegments(sql::Database& db) {
  db.exec(
      "CREATE TABLE segments_v3(sentence TEXT NOT NULL REFERENCES sentences(id), idx INTEGER NOT NULL, phoneme TEXT "
      "NOT NULL, begin_us INTEGER NOT NULL, end_us INTEGER NOT NULL, PRIMARY KEY(sentence, idx)) WITHOUT ROWID;"
      "INSERT INTO segments_v3(sentence, idx, phoneme, begin_us, end_us) SELECT sentence, idx, phoneme, "
      "CAST(round(begin_s * 1e6) AS INTEGER), CAST(round(end_s * 1e6) AS INTEGER) FROM segments;"
      "DROP TABLE segments; ALTER TABLE segments_v3 RENAME TO segments;");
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
    sql::Transaction t(db);
    if (v.catalog < 2) {
      progress.report(0.05, "converting the sample rows");
      if (!hasTable(db, "samples"))
        throw DataError("the catalog of version 1 has no samples table", ErrorContext::inFile(cat));
      convertSamples(db, r);
      progress.report(0.3, "converting the cepstra");
      convertAcoustics(db, r);
      db.exec("DROP TABLE IF EXISTS viseme_lookup");  // computed from the frames now
    } else if (v.catalog == 2) {
      progress.report(0.05, "coding the sample and acoustic blocks again");
      recodeBlocks(db, r);
    }
    progress.report(0.4, "converting the frame rows");
    if (!hasTable(db, "frames"))
      throw DataError("the catalog of version " + std::to_string(v.catalog) + " has no frames table",
                      ErrorContext::inFile(cat));
    convertFrames(db, r);
    convertSegments(db);
    progress.report(0.6, "recomputing the weights and distances from the converted features");
    catalog::recomputeDerived(db);
    db.exec("UPDATE meta SET value = '" + std::to_string(ModelDatabase::kVersion) + "' WHERE key = 'version'");
    t.commit();
    r.upgraded = true;
    db.exec("PRAGMA wal_checkpoint(TRUNCATE)");
    if (options.compact) {
      progress.report(0.8, "compacting the catalog");
      // (a page size changes only outside WAL; back in WAL the log starts empty)
      db.exec("PRAGMA journal_mode=DELETE; PRAGMA page_size=" + std::to_string(sql::Database::kPageSize) +
              "; VACUUM; PRAGMA journal_mode=WAL;");
    }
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
