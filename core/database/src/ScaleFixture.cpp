#include "thead/database/ScaleFixture.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <random>
#include <set>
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

constexpr const char* kGrownKey = "grown_from";  // meta key naming the source of a grown model

/// The perturbations: next(sd) a number's move by up to sd * share; pca() moves each PCA
/// coefficient of a part by up to its sd * share.
struct Jitter {
  std::mt19937 rng;
  double share = 0;
  std::map<std::string, std::vector<float>> pcaSd;  // part -> per-coefficient standard deviation
  double next(double sd) { return std::uniform_real_distribution<double>(-1, 1)(rng) * sd * share; }
  void pca(const std::string& part, std::vector<float>& x) {
    const auto it = pcaSd.find(part);
    for (size_t k = 0; it != pcaSd.end() && k < x.size() && k < it->second.size(); ++k)
      x[k] += static_cast<float>(next(it->second[k]));
  }
};

/// A target that exists must be a model this function grew (it is replaced); anything else is
/// refused rather than deleted.
void clearTarget(const fs::path& target) {
  if (!fs::exists(target)) return;
  const fs::path cat = target / ModelDatabase::kCatalogName;
  bool grown = false;
  if (fs::exists(cat)) {
    sql::Database db(cat, false);
    auto q = db.prepare(std::string("SELECT 1 FROM meta WHERE key = '") + kGrownKey + "'");
    grown = q.step();
  }
  if (!grown)
    throw IoError("the target exists and is not a grown model: choose a new folder", ErrorContext::inFile(target));
  fs::remove_all(target);
}

/// Everything of the source folder but its catalog and archives.
void copyFolder(const fs::path& source, const fs::path& target) {
  fs::create_directories(target / "parts");
  for (const auto& e : fs::directory_iterator(source)) {
    const std::string name = e.path().filename().string();
    if (name == "parts" || name.rfind(ModelDatabase::kCatalogName, 0) == 0) continue;
    fs::copy(e.path(), target / name, fs::copy_options::recursive);
  }
}

/// A part of the source: its sample blocks (by ordinal), count and archive size.
struct SourcePart {
  std::vector<catalog::BlockRead> blocks;
  bool crops = false;  // a part that is a crop of the frame (its blocks keep the crop origins)
  int64_t samples = 0, archiveBytes = 0;
};

/// A sentence's frames in the source, with its discards.
struct SourceFrames {
  std::vector<catalog::FrameRow> rows;
  std::map<int64_t, std::string> discards;
};

struct SourceShape {
  int64_t maxFrameId = 0;
  std::map<std::string, SourceFrames> frames;
  std::vector<std::pair<std::string, int64_t>> sentences;  // by their first sample ordinal: id, frames
  std::map<std::string, SourcePart> parts;
};

SourceShape readShape(sql::Database& db, const fs::path& source) {
  SourceShape s;
  {
    auto q = db.prepare("SELECT COALESCE(MAX(last_id), 0) FROM frame_blocks");
    q.step();
    s.maxFrameId = q.integer(0);
  }
  catalog::forEachFrameBlock(
      db, true,
      [&](const std::string& sentence, const catalog::FramePlace& place, std::vector<catalog::FrameRow>& rows) {
        SourceFrames& f = s.frames[sentence];
        f.rows = std::move(rows);
        f.discards = catalog::readDiscards(db, place.firstId, place.lastId);
      });
  auto q = db.prepare("SELECT name, normalized FROM parts ORDER BY rowid");
  while (q.step()) {
    SourcePart& p = s.parts[q.text(0)];
    p.crops = q.integer(1) == 0;
    p.blocks = catalog::readSampleBlocks(db, q.text(0), true);
    for (const auto& b : p.blocks) p.samples += b.place.count;
    p.archiveBytes = static_cast<int64_t>(fs::file_size(source / "parts" / (q.text(0) + ".samples")));
    if (s.sentences.empty())
      for (const auto& b : p.blocks) s.sentences.emplace_back(b.sentence, b.place.count);
  }
  if (s.sentences.empty()) throw DataError("the model has no samples to grow", ErrorContext::inFile(db.path()));
  return s;
}

/// The geometric features a copy perturbs.
constexpr int kJittered[] = {catalog::kMouthWidth, catalog::kUpperLip, catalog::kLowerLip, catalog::kOpening,
                             catalog::kEyeHeight};

/// The standard deviations the perturbations scale by: of each geometric feature (kJittered, by
/// its FrameValue) and of each part's PCA coefficients.
std::map<int, double> featureSd(const SourceShape& shape, Jitter& jitter) {
  std::map<int, double> sd;
  for (int c : kJittered) {
    double sum = 0, sq = 0;
    int64_t n = 0;
    for (const auto& [sentence, f] : shape.frames)
      for (const auto& r : f.rows)
        if (std::isfinite(r.values[c])) sum += r.values[c], sq += r.values[c] * r.values[c], ++n;
    const double m = n ? sum / n : 0;
    sd[c] = n ? std::sqrt(std::max(0.0, sq / n - m * m)) : 0;
  }
  for (const auto& [part, p] : shape.parts) {
    std::vector<double> sum, sq;
    int64_t n = 0;
    for (const auto& b : p.blocks)
      for (const auto& r : b.rows) {
        if (r.pca.empty()) continue;
        sum.resize(std::max(sum.size(), r.pca.size())), sq.resize(sum.size());
        for (size_t k = 0; k < r.pca.size(); ++k) sum[k] += r.pca[k], sq[k] += double(r.pca[k]) * r.pca[k];
        ++n;
      }
    std::vector<float>& out = jitter.pcaSd[part];
    for (size_t k = 0; k < sum.size(); ++k) {
      const double m = sum[k] / n;
      out.push_back(static_cast<float>(std::sqrt(std::max(0.0, sq[k] / n - m * m))));
    }
  }
  return sd;
}

/// Inserts copy k (1, 2, ...) of the first `take` sentences of the source rows; ends: each part's
/// archive end (bytes) after its samples.
void insertCopy(sql::Database& db, const SourceShape& shape, size_t take, int k, const std::map<int, double>& sd,
                Jitter& jitter, std::map<std::string, int64_t>& ends) {
  db.exec("DELETE FROM copy_sentences");
  {
    auto q = db.prepare("INSERT INTO copy_sentences(id) VALUES (?)");
    for (size_t i = 0; i < take; ++i) q.bind(1, shape.sentences[i].first).run();
  }
  const std::string suffix = "~" + std::to_string(k);
  const int64_t idOffset = shape.maxFrameId * k;
  auto nsentences = db.prepare(
      "INSERT INTO sentences(id, ord, transcript, frames, fps, used) SELECT id || ?1, ord + ?2, transcript, frames, "
      "fps, "
      "used FROM sentences WHERE id IN (SELECT id FROM copy_sentences)");
  nsentences.bind(1, suffix).bind(2, static_cast<int64_t>(shape.sentences.size()) * k).run();
  auto nsegments = db.prepare(
      "INSERT INTO segments(sentence, idx, phoneme, begin_us, end_us) SELECT sentence || ?1, idx, phoneme, "
      "begin_us, end_us "
      "FROM segments WHERE sentence IN (SELECT id FROM copy_sentences)");
  nsegments.bind(1, suffix).run();
  auto discard = db.prepare("INSERT INTO discards(id, reason) VALUES (?, ?)");
  for (size_t i = 0; i < take; ++i) {
    auto it = shape.frames.find(shape.sentences[i].first);
    if (it == shape.frames.end()) continue;
    std::vector<catalog::FrameRow> rows = it->second.rows;
    for (auto& r : rows) {
      for (int c : kJittered)
        if (std::isfinite(r.values[c])) r.values[c] += jitter.next(sd.at(c));
      r.id += idOffset;
    }
    for (const auto& [id, reason] : it->second.discards) discard.bind(1, id + idOffset).bind(2, reason).run();
    catalog::writeFrameBlock(db, shape.sentences[i].first + suffix, rows);
  }
  std::set<std::string> taken;
  for (size_t i = 0; i < take; ++i) taken.insert(shape.sentences[i].first);
  for (const auto& [part, p] : shape.parts)
    for (const catalog::BlockRead& b : p.blocks) {
      if (!taken.count(b.sentence) || p.crops) continue;  // (no base-face crops for the copies)
      std::vector<catalog::SampleRow> rows = b.rows;
      for (auto& r : rows) {
        r.frameId += idOffset, r.ordinal += p.samples * k, r.keyOrdinal += p.samples * k;
        r.offset += p.archiveBytes * k;
        jitter.pca(part, r.pca);
        ends[part] = std::max(ends[part], r.offset + r.size);
      }
      catalog::writeSampleBlock(db, part, b.sentence + suffix, rows, p.crops);
    }
  auto nacoustics = db.prepare(
      "INSERT INTO acoustic_blocks(sentence, first_frame, data) SELECT sentence || ?1, first_frame + ?2, data FROM "
      "acoustic_blocks WHERE sentence IN (SELECT id FROM copy_sentences)");
  nacoustics.bind(1, suffix).bind(2, idOffset).run();
}

/// The parts' sample counts and archive sizes after the copies, checked: every part's ordinals
/// run without a gap (the source's parts keep their samples in the same sentence order).
void updateParts(sql::Database& db, const fs::path& target) {
  auto q = db.prepare("SELECT part, SUM(samples), MAX(first_ordinal + samples) FROM sample_blocks GROUP BY part");
  auto u = db.prepare("UPDATE parts SET samples = ?, bytes = ? WHERE name = ?");
  while (q.step()) {
    if (q.integer(2) != q.integer(1))
      throw DataError("the parts of the source keep their samples in different orders; it cannot be grown",
                      ErrorContext::inFile(db.path()));
    const int64_t bytes = static_cast<int64_t>(fs::file_size(target / "parts" / (q.text(0) + ".samples")));
    u.bind(1, q.integer(1)).bind(2, bytes).bind(3, q.text(0)).run();
  }
}

/// Each part's archive written `copies` times, the last only up to its last used sample.
void repeatArchives(const fs::path& source, const fs::path& target, const SourceShape& shape, int wholeCopies,
                    const std::map<std::string, int64_t>& lastCopyBytes) {
  for (const auto& [part, p] : shape.parts) {
    const int64_t bytes = p.archiveBytes;
    const fs::path in = source / "parts" / (part + ".samples"), out = target / "parts" / (part + ".samples");
    std::ifstream is(in, std::ios::binary);
    std::vector<char> data(static_cast<size_t>(bytes));
    if (!is.read(data.data(), bytes)) throw IoError("cannot read the sample archive", ErrorContext::inFile(in));
    std::ofstream os(out, std::ios::binary | std::ios::trunc);
    for (int c = 0; c < (p.crops ? 1 : wholeCopies); ++c) os.write(data.data(), bytes);  // (crops: the source's)
    auto it = lastCopyBytes.find(part);
    if (it != lastCopyBytes.end() && !p.crops) os.write(data.data(), it->second);
    if (!os.flush()) throw IoError("cannot write the grown archive (disk full?)", ErrorContext::inFile(out));
  }
}

/// The source's manifest with the grown counts.
void writeManifest(const fs::path& source, const fs::path& target, sql::Database& db) {
  nlohmann::ordered_json j = readManifestJson(source / ModelDatabase::kManifestName);
  auto count = [&](const std::string& sql) {
    auto q = db.prepare(sql);
    q.step();
    return q.integer(0);
  };
  j["sentences"] = count("SELECT COUNT(*) FROM sentences");
  j["frames"] = count("SELECT COALESCE(SUM(frames), 0) FROM frame_blocks");
  j["grown_from"] = fs::absolute(source).string();
  if (j.contains("parts") && j["parts"].is_array())
    for (auto& p : j["parts"]) {
      auto q = db.prepare("SELECT samples, bytes FROM parts WHERE name = ?");
      q.bind(1, p.value("name", std::string()));
      if (q.step()) p["samples"] = q.integer(0), p["bytes"] = q.integer(1);
    }
  writeTextFile(target / ModelDatabase::kManifestName, j.dump(2) + "\n");
}

}  // namespace

GrowModelResult growModel(const fs::path& source, const fs::path& target, const GrowModelOptions& options,
                          ProgressSink& progress) {
  if (!options.isValid()) throw DataError("growModel: frames must be > 0 and perturbation in [0, 1]");
  ModelDatabase::open(source);  // a model of this version, else the clear error
  clearTarget(target);
  progress.report(0, "copying the model");
  copyFolder(source, target);
  const fs::path cat = target / ModelDatabase::kCatalogName;
  {
    sql::Database src(source / ModelDatabase::kCatalogName, false);
    auto q = src.prepare("VACUUM INTO ?");
    q.bind(1, cat.string()).run();
  }
  sql::Database db(cat, false);
  Jitter jitter{std::mt19937(options.seed), options.perturbation, {}};
  const SourceShape shape = readShape(db, source);
  const std::map<int, double> sd = featureSd(shape, jitter);
  db.exec("CREATE TEMP TABLE copy_sentences(id TEXT PRIMARY KEY); DELETE FROM history;");

  GrowModelResult r;
  int64_t sourceFrames = 0;
  for (const auto& s : shape.sentences) sourceFrames += s.second;
  int64_t frames = sourceFrames;
  int k = 1, whole = 1;
  std::map<std::string, int64_t> lastCopyBytes;
  while (frames < options.frames) {
    if (progress.cancelRequested()) return r.cancelled = true, r;
    size_t take = 0;
    int64_t added = 0;
    while (take < shape.sentences.size() && frames + added < options.frames) added += shape.sentences[take++].second;
    sql::Transaction t(db);
    std::map<std::string, int64_t> ends;
    insertCopy(db, shape, take, k, sd, jitter, ends);
    if (take == shape.sentences.size()) {
      ++whole;
    } else {  // a partial copy: its archives end at its last sample
      for (const auto& [part, end] : ends) lastCopyBytes[part] = end - shape.parts.at(part).archiveBytes * k;
    }
    t.commit();
    frames += added;
    ++k;
    progress.report(0.8 * static_cast<double>(frames) / static_cast<double>(options.frames), "copying sentences");
  }
  progress.report(0.8, "writing the archives");
  repeatArchives(source, target, shape, whole, lastCopyBytes);
  progress.report(0.85, "recomputing the weights and distances");
  {
    sql::Transaction t(db);
    updateParts(db, target);
    catalog::recomputeDerived(db);
    auto m = db.prepare("INSERT OR REPLACE INTO meta(key, value) VALUES (?, ?)");
    m.bind(1, kGrownKey).bind(2, fs::absolute(source).string()).run();
    t.commit();
  }
  db.exec("VACUUM; PRAGMA wal_checkpoint(TRUNCATE);");  // (packed as a build leaves a catalog)
  writeManifest(source, target, db);
  r.frames = frames;
  r.copies = k;
  r.sentences = static_cast<int>(shape.sentences.size());
  {
    auto q = db.prepare("SELECT COUNT(*) FROM sentences");
    q.step();
    r.sentences = static_cast<int>(q.integer(0));
  }
  r.catalogBytes = static_cast<int64_t>(fs::file_size(cat));
  for (const auto& [part, p] : shape.parts)
    r.archiveBytes += static_cast<int64_t>(fs::file_size(target / "parts" / (part + ".samples")));
  progress.report(1, "grown");
  return r;
}

}  // namespace thead::core
