#include "Catalog.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <set>

#include "FrameBlocks.h"
#include "SampleBlocks.h"
#include "thead/base/Error.h"
#include "thead/phonetics/VisemeHierarchy.h"

namespace thead::core::catalog {

std::vector<FrameLabel> labelFrames(const std::vector<Segment>& segments, const std::vector<double>& times) {
  std::vector<FrameLabel> out(times.size());
  std::vector<int> segOf(times.size(), -1);
  size_t s = 0;
  for (size_t i = 0; i < times.size(); ++i) {
    const double t = times[i];
    while (s < segments.size() && segments[s].range.end.count() <= t) ++s;
    FrameLabel& l = out[i];
    if (s < segments.size() && segments[s].range.begin.count() <= t) {
      const Segment& g = segments[s];
      segOf[i] = static_cast<int>(s);
      l.phoneme = g.phoneme;
      l.previous = s > 0 ? segments[s - 1].phoneme : Phoneme::Sil;
      l.next = s + 1 < segments.size() ? segments[s + 1].phoneme : Phoneme::Sil;
      const double d = g.range.duration().count();
      l.position = d > 0 ? (t - g.range.begin.count()) / d : 0;
    } else {
      l.phoneme = Phoneme::Sil;  // a gap between labelled segments is silence
      l.previous = s > 0 && s - 1 < segments.size() ? segments[s - 1].phoneme : Phoneme::Sil;
      l.next = s < segments.size() ? segments[s].phoneme : Phoneme::Sil;
    }
  }
  // The frame nearest each segment's centre.
  std::map<int, std::pair<double, size_t>> best;
  for (size_t i = 0; i < times.size(); ++i) {
    if (segOf[i] < 0) continue;
    double d = std::abs(times[i] - segments[segOf[i]].range.center().count());
    auto it = best.find(segOf[i]);
    if (it == best.end() || d < it->second.first) best[segOf[i]] = {d, i};
  }
  for (const auto& [seg, b] : best) out[b.second].atCentre = true;
  return out;
}

void relabelSentence(sql::Database& db, const std::string& sentence) {
  std::vector<Segment> segs;
  {
    auto q = db.prepare("SELECT phoneme, begin_us, end_us FROM segments WHERE sentence = ? ORDER BY idx");
    q.bind(1, sentence);
    while (q.step()) {
      auto p = phonemeFromName(q.text(0));
      segs.push_back({p.value_or(Phoneme::Sil),
                      TimeRange{Seconds(segmentSeconds(q.integer(1))), Seconds(segmentSeconds(q.integer(2)))}});
    }
  }
  FrameBlockReader reader(db);
  std::vector<FrameRow> rows = reader.sentence(sentence);
  std::vector<double> times;
  for (const FrameRow& f : rows) times.push_back(f.time);
  const std::vector<FrameLabel> labels = labelFrames(segs, times);
  for (size_t i = 0; i < rows.size(); ++i) {
    const FrameLabel& l = labels[i];
    rows[i].phoneme = l.phoneme, rows[i].previous = l.previous, rows[i].next = l.next;
    rows[i].segmentPosition = l.position, rows[i].atCentre = l.atCentre;
  }
  writeFrameBlock(db, sentence, rows);
}

namespace {

/// Appends a kept frame's features (its geometry, kFrameValue order) with its sample's PCA
/// coefficients to f.
void appendFeatureRow(const FrameRow& frame, const std::vector<float>& pca, LabelledFeatures& f) {
  if (f.names.empty()) {
    f.names = {"mouth_width_mm", "upper_lip_mm", "lower_lip_mm", "opening_mm"};
    for (size_t i = 0; i < pca.size(); ++i) f.names.push_back("pca_" + std::to_string(i + 1));
  }
  std::vector<float> row;
  row.reserve(f.names.size());
  for (int c : {kMouthWidth, kUpperLip, kLowerLip, kOpening}) row.push_back(static_cast<float>(frame.values[c]));
  row.insert(row.end(), pca.begin(), pca.begin() + std::min(pca.size(), f.names.size() - 4));
  row.resize(f.names.size(), 0.f);
  f.rows.push_back(std::move(row));
  f.phonemes.push_back(frame.phoneme);
  f.atCentre.push_back(frame.atCentre ? 1 : 0);
  f.frameIds.push_back(frame.id);
}

/// Appends the kept frames a block of samples holds, with their coefficients, by frame id.
void appendBlock(sql::Database& db, FrameBlockReader& frames, const BlockRead& b, LabelledFeatures& f) {
  const std::vector<FrameRow>& rows = frames.sentence(b.sentence);
  if (rows.empty()) return;
  const std::map<int64_t, std::string> discards = readDiscards(db, rows.front().id, rows.back().id);
  size_t r = 0;
  for (const FrameRow& frame : rows) {
    if (frame.id < b.place.firstFrame || frame.id > b.place.lastFrame || discards.count(frame.id)) continue;
    while (r < b.rows.size() && b.rows[r].frameId < frame.id) ++r;
    if (r < b.rows.size() && b.rows[r].frameId == frame.id) appendFeatureRow(frame, b.rows[r].pca, f);
  }
}

}  // namespace

LabelledFeatures loadFeatures(sql::Database& db, const std::string& part) {
  LabelledFeatures f;
  FrameBlockReader frames(db);
  forEachSampleBlock(db, part, true, [&](const BlockRead& b) { appendBlock(db, frames, b, f); });
  if (f.names.empty()) f.names = {"mouth_width_mm", "upper_lip_mm", "lower_lip_mm", "opening_mm"};
  return f;
}

LabelledFeatures loadFeatures(sql::Database& db, const std::string& part, const std::vector<std::string>& sentences) {
  LabelledFeatures f;
  FrameBlockReader frames(db);
  for (const BlockRead& b : readSampleBlocksOf(db, part, sentences)) appendBlock(db, frames, b, f);
  return f;
}

int visemeLevel(sql::Database& db) {
  auto q = db.prepare("SELECT value FROM meta WHERE key = 'viseme_level'");
  return q.step() ? std::stoi(q.text(0)) : 3;
}

namespace {

/// The change token (ModelDatabase::changeToken): its table and a trigger for each write to
/// every other table.
void ensureChangeToken(sql::Database& db) {
  db.exec(
      "CREATE TABLE IF NOT EXISTS catalog_change(id INTEGER PRIMARY KEY CHECK (id = 1), token INTEGER NOT NULL);"
      "INSERT OR IGNORE INTO catalog_change(id, token) VALUES (1, random());");
  std::vector<std::string> tables;
  auto q = db.prepare(
      "SELECT name FROM sqlite_schema WHERE type = 'table' AND name NOT LIKE 'sqlite_%' AND name != 'catalog_change'");
  while (q.step()) tables.push_back(q.text(0));
  auto quoted = [](const std::string& name) {
    std::string out = "\"";
    for (char c : name) out += c == '"' ? std::string("\"\"") : std::string(1, c);
    return out + "\"";
  };
  for (const std::string& t : tables)
    for (const char* op : {"INSERT", "UPDATE", "DELETE"})
      db.exec("CREATE TRIGGER IF NOT EXISTS " + quoted("catalog_change_" + t + "_" + op) + " AFTER " + op + " ON " +
              quoted(t) + " BEGIN UPDATE catalog_change SET token = random() WHERE id = 1; END;");
}

/// The tables of the statistics behind the derived ones, and what keeps them honest: a program
/// that rewrites the feature weights without knowing them (an older thead) drops them.
void ensureDerivedState(sql::Database& db) {
  ensureChangeToken(db);
  db.exec(
      "CREATE TABLE IF NOT EXISTS feature_statistics(idx INTEGER PRIMARY KEY, name TEXT NOT NULL, lo REAL NOT NULL, "
      "hi REAL NOT NULL, n REAL NOT NULL, sum REAL NOT NULL, sum_sq REAL NOT NULL, bins INTEGER NOT NULL, "
      "min_class INTEGER NOT NULL, counts BLOB NOT NULL);"
      "CREATE TABLE IF NOT EXISTS centre_medians(phoneme TEXT PRIMARY KEY, samples INTEGER NOT NULL, threshold "
      "INTEGER NOT NULL, medians BLOB);"
      "CREATE TRIGGER IF NOT EXISTS feature_weights_rewritten AFTER DELETE ON feature_weights BEGIN DELETE FROM "
      "feature_statistics; DELETE FROM centre_medians; END;");
}

bool hasDerivedState(sql::Database& db) {
  auto q = db.prepare("SELECT 1 FROM sqlite_schema WHERE name = 'feature_statistics'");
  if (!q.step()) return false;
  auto n = db.prepare("SELECT COUNT(*) FROM feature_statistics");
  n.step();
  auto w = db.prepare("SELECT COUNT(*) FROM feature_weights");
  w.step();
  return n.integer(0) > 0 && n.integer(0) == w.integer(0);
}

void writeStatistics(sql::Database& db, const FeatureStatistics& st) {
  auto q = db.prepare(
      "INSERT OR REPLACE INTO feature_statistics(idx, name, lo, hi, n, sum, sum_sq, bins, min_class, counts) VALUES "
      "(?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  for (size_t i = 0; i < st.features.size(); ++i) {
    const auto& x = st.features[i];
    q.bind(1, static_cast<int64_t>(i)).bind(2, x.name).bind(3, x.lo).bind(4, x.hi).bind(5, x.n).bind(6, x.sum);
    q.bind(7, x.sumSq).bind(8, st.bins).bind(9, st.minClassSize);
    q.bindBlob(10, x.counts.data(), x.counts.size() * sizeof(int64_t)).run();
  }
}

FeatureStatistics readStatistics(sql::Database& db) {
  FeatureStatistics st;
  auto q =
      db.prepare("SELECT name, lo, hi, n, sum, sum_sq, bins, min_class, counts FROM feature_statistics ORDER BY idx");
  while (q.step()) {
    FeatureStatistics::Feature x;
    x.name = q.text(0);
    x.lo = q.real(1), x.hi = q.real(2), x.n = q.real(3), x.sum = q.real(4), x.sumSq = q.real(5);
    st.bins = static_cast<int>(q.integer(6));
    st.minClassSize = static_cast<int>(q.integer(7));
    int bytes = 0;
    const void* blob = q.blob(8, &bytes);
    x.counts.resize(static_cast<size_t>(bytes) / sizeof(int64_t));
    if (blob && !x.counts.empty()) std::memcpy(x.counts.data(), blob, x.counts.size() * sizeof(int64_t));
    // A count is of frames: at most a model's (2^40 keeps every sum of them far from overflow).
    constexpr int64_t kMaxCount = int64_t(1) << 40;
    const bool countsGood =
        std::all_of(x.counts.begin(), x.counts.end(), [&](int64_t c) { return c >= 0 && c <= kMaxCount; });
    if (st.bins < 1 || x.counts.size() != static_cast<size_t>(kPhonemeCount) * st.bins || !(x.hi > x.lo) ||
        !countsGood || !std::isfinite(x.lo) || !std::isfinite(x.hi) || !std::isfinite(x.n) || !std::isfinite(x.sum) ||
        !std::isfinite(x.sumSq))
      throw DataError("the catalog's feature statistics are damaged (feature " + x.name + ")",
                      ErrorContext::inFile(db.path()));
    st.features.push_back(std::move(x));
  }
  return st;
}

/// A threshold as the table keeps it: -1 for kEveryFrame.
int64_t storedThreshold(uint64_t t) { return t == CentreMedians::kEveryFrame ? -1 : static_cast<int64_t>(t); }

void writeMedian(sql::Database& db, Phoneme p, int samples, uint64_t threshold, const std::vector<float>& median) {
  auto q =
      db.prepare("INSERT OR REPLACE INTO centre_medians(phoneme, samples, threshold, medians) VALUES (?, ?, ?, ?)");
  q.bind(1, phonemeName(p)).bind(2, samples).bind(3, storedThreshold(threshold));
  q.bindBlob(4, median.data(), median.size() * sizeof(float)).run();
}

CentreMedians readMedians(sql::Database& db) {
  CentreMedians m;
  auto q = db.prepare("SELECT phoneme, samples, threshold, medians FROM centre_medians");
  while (q.step()) {
    const auto p = phonemeFromName(q.text(0));
    if (!p) continue;
    m.samples[index(*p)] = static_cast<int>(q.integer(1));
    m.threshold[index(*p)] = q.integer(2) < 0 ? CentreMedians::kEveryFrame : static_cast<uint64_t>(q.integer(2));
    m.median[index(*p)] = q.floats(3);
  }
  return m;
}

/// The ids of some phonemes' kept frames at segment centres that their medians take
/// (centreHash, kMaxCentreFrames), through centre_frames; every phoneme asked has an entry.
std::map<int, std::vector<int64_t>> chosenCentreIds(sql::Database& db, const std::vector<int>& phonemes) {
  std::map<int, std::vector<int64_t>> out;
  auto q = db.prepare("SELECT id FROM centre_frames WHERE phoneme = ? ORDER BY hash, id LIMIT ?");
  for (int p : phonemes) {
    std::vector<int64_t>& ids = out[p];
    q.bind(1, phonemeName(static_cast<Phoneme>(p))).bind(2, kMaxCentreFrames);
    while (q.step()) ids.push_back(q.integer(0));
    q.reset();
  }
  return out;
}

/// The feature rows of frames (id, phoneme), by phoneme: all read in id order, so that each
/// sentence's blocks are decoded once for all of them, and only as far as the last frame asked.
/// A frame without a mouth sample, or not found, has no row.
std::map<int, LabelledFeatures> readCentreRows(sql::Database& db, std::vector<std::pair<int64_t, int>> ids) {
  std::map<int, LabelledFeatures> out;
  std::sort(ids.begin(), ids.end());
  std::vector<int64_t> sorted;
  for (const auto& idPhoneme : ids) sorted.push_back(idPhoneme.first);
  SampleBlockReader mouth(db, "mouth");
  FrameBlockReader frames(db);
  for (const auto& idPhoneme : ids) {
    const std::optional<FrameRow> frame = frames.find(idPhoneme.first, nullptr, &sorted);
    if (!frame) continue;
    if (const std::optional<SampleRow> r = mouth.find(frame->id, &sorted))
      appendFeatureRow(*frame, r->pca, out[idPhoneme.second]);
  }
  return out;
}

void insertWeights(sql::Database& db, const std::vector<FeatureDiscrimination>& w) {
  auto iw = db.prepare(
      "INSERT INTO feature_weights(idx, name, overlap, weight, mean, stddev) VALUES (?, ?, ?, ?, ?, ?) ON "
      "CONFLICT(idx) DO UPDATE SET name = excluded.name, overlap = excluded.overlap, weight = "
      "excluded.weight, mean = excluded.mean, stddev = excluded.stddev");
  for (size_t i = 0; i < w.size(); ++i)
    iw.bind(1, static_cast<int64_t>(i))
        .bind(2, w[i].name)
        .bind(3, w[i].overlap)
        .bind(4, w[i].weight)
        .bind(5, w[i].mean)
        .bind(6, w[i].stddev)
        .run();
}

void insertDistances(sql::Database& db, const VisemeDistanceMatrix& m) {
  auto id = db.prepare("INSERT OR REPLACE INTO viseme_distance(a, b, distance) VALUES (?, ?, ?)");
  for (int a = 0; a < kPhonemeCount; ++a)
    for (int b = 0; b < kPhonemeCount; ++b)
      id.bind(1, phonemeName(static_cast<Phoneme>(a)))
          .bind(2, phonemeName(static_cast<Phoneme>(b)))
          .bind(3, static_cast<double>(m.d[a][b]))
          .run();
}

}  // namespace

void recomputeDerived(sql::Database& db) {
  ensureDerivedState(db);
  LabelledFeatures data = loadFeatures(db, "mouth");
  // (the trigger empties the statistics with the weights)
  db.exec("DELETE FROM feature_weights; DELETE FROM viseme_distance;");
  if (!data.rows.empty()) {
    const FeatureStatistics st = FeatureStatistics::compute(data);
    const CentreMedians med = centreMedians(data);
    const std::vector<FeatureDiscrimination> w = st.discrimination();
    insertWeights(db, w);
    insertDistances(db, visemeDistances(med, w));
    writeStatistics(db, st);
    for (int p = 0; p < kPhonemeCount; ++p)
      if (med.samples[p] > 0) writeMedian(db, static_cast<Phoneme>(p), med.samples[p], med.threshold[p], med.median[p]);
  }
}

DerivedUpdate::DerivedUpdate(sql::Database& db, std::vector<std::string> sentences, CentreRowCache* cache)
    : db_(db), sentences_(std::move(sentences)), cache_(cache) {
  db_.exec("PRAGMA cache_size=" + std::to_string(-sql::Database::kEditCacheKiB));  // (kept from here on)
  if (cache_) {
    // Another connection's commit, or an edit of ours that did not commit, leaves rows that may
    // be wrong: none are kept. Until this edit commits, none are right.
    const int64_t version = db_.dataVersion();
    if (cache_->dataVersion != version) cache_->rows.clear();
    cache_->dataVersion.reset();
    cache_->editVersion = version;
  }
  before_ = loadFeatures(db_, "mouth", sentences_);
}

void DerivedUpdate::recomputeAll() {
  if (cache_) cache_->rows.clear();
  recomputeDerived(db_);
}

std::map<int, LabelledFeatures> DerivedUpdate::chosenRows(const std::vector<int>& phonemes,
                                                          const LabelledFeatures& after) {
  const std::map<int, std::vector<int64_t>> chosen = chosenCentreIds(db_, phonemes);
  std::map<int, std::map<int64_t, std::vector<float>>> known;  // per phoneme: the rows had without a read
  std::vector<std::pair<int64_t, int>> missing;                // (id, phoneme) to read from the blocks
  for (const auto& [p, ids] : chosen) {
    std::map<int64_t, std::vector<float>>& k = known[p];
    if (cache_)
      if (auto it = cache_->rows.find(p); it != cache_->rows.end()) k = std::move(it->second);
    for (int64_t id : before_.frameIds) k.erase(id);  // the edited sentences' rows as they were
    for (size_t i = 0; i < after.rows.size(); ++i)
      if (after.atCentre[i] && index(after.phonemes[i]) == p) k[after.frameIds[i]] = after.rows[i];
    for (int64_t id : ids)
      if (!k.count(id)) missing.emplace_back(id, p);
  }
  std::map<int, LabelledFeatures> read = readCentreRows(db_, missing);
  for (const auto& [id, p] : missing) known[p][id];  // (no row: an empty one, not read again)
  for (auto& [p, rows] : read)
    for (size_t i = 0; i < rows.rows.size(); ++i) known[p][rows.frameIds[i]] = std::move(rows.rows[i]);
  std::map<int, LabelledFeatures> out;
  for (const auto& [p, ids] : chosen) {
    LabelledFeatures& f = out[p];
    std::map<int64_t, std::vector<float>>& k = known[p];
    std::map<int64_t, std::vector<float>> kept;
    for (int64_t id : ids) {
      std::vector<float>& row = k[id];
      if (!row.empty()) f.rows.push_back(row), f.frameIds.push_back(id);
      kept.emplace(id, std::move(row));
    }
    if (cache_) cache_->rows[p] = std::move(kept);
  }
  return out;
}

void DerivedUpdate::apply() {
  if (!hasDerivedState(db_)) return recomputeAll();
  const LabelledFeatures after = loadFeatures(db_, "mouth", sentences_);
  FeatureStatistics st;
  try {
    st = readStatistics(db_);
  } catch (const DataError&) {
    return recomputeAll();  // damaged statistics: what they summarize is still there
  }
  // The rows that changed: gone, new, or with other labels or values.
  struct Row {
    const LabelledFeatures* from;
    size_t i;
  };
  std::map<int64_t, Row> old, now;
  for (size_t i = 0; i < before_.rows.size(); ++i) old[before_.frameIds[i]] = {&before_, i};
  for (size_t i = 0; i < after.rows.size(); ++i) now[after.frameIds[i]] = {&after, i};
  auto same = [](const Row& a, const Row& b) {
    const auto &x = *a.from, &y = *b.from;
    return x.phonemes[a.i] == y.phonemes[b.i] && x.atCentre[a.i] == y.atCentre[b.i] &&
           std::equal(x.rows[a.i].begin(), x.rows[a.i].end(), y.rows[b.i].begin(), y.rows[b.i].end(),
                      [](float u, float v) { return u == v || (u != u && v != v); });
  };
  std::map<int, uint64_t> centres;  // phonemes whose centre frames changed: the least hash that changed
  auto change = [&](int64_t id, const Row& r, int sign) {
    const Phoneme p = r.from->phonemes[r.i];
    if (r.from->rows[r.i].size() != st.features.size()) throw DataError("feature count changed");
    st.add(r.from->rows[r.i], p, sign);
    if (r.from->atCentre[r.i]) {
      auto [it, added] = centres.emplace(index(p), centreHash(id));
      it->second = std::min(it->second, centreHash(id));
    }
  };
  size_t changed = 0;
  try {
    for (const auto& [id, r] : old)
      if (auto it = now.find(id); it == now.end() || !same(r, it->second)) change(id, r, -1), ++changed;
    for (const auto& [id, r] : now)
      if (auto it = old.find(id); it == old.end() || !same(r, it->second)) change(id, r, +1), ++changed;
  } catch (const DataError&) {
    return recomputeAll();  // rows of another shape than the statistics': start again
  }
  if (changed == 0) return;  // nothing the derived tables see changed
  for (const auto& f : st.features)
    if (f.n <= 0) return recomputeAll();  // no kept frame measured: as a full recompute leaves it
  CentreMedians medians = readMedians(db_);
  // A phoneme with more centre frames than its medians take changes only when one of the chosen
  // ones (a hash at most the threshold) went or a new one would be chosen.
  std::vector<int> recompute;
  for (const auto& [p, least] : centres)
    if (least <= medians.threshold[p]) recompute.push_back(p);
  const std::map<int, LabelledFeatures> centreFeatures = chosenRows(recompute, after);
  for (int p : recompute) {
    const LabelledFeatures& rows = centreFeatures.at(p);
    if (rows.rows.empty()) {
      auto d = db_.prepare("DELETE FROM centre_medians WHERE phoneme = ?");
      d.bind(1, phonemeName(static_cast<Phoneme>(p))).run();
      medians.samples[p] = 0, medians.median[p].clear(), medians.threshold[p] = CentreMedians::kEveryFrame;
      continue;
    }
    medians.samples[p] = static_cast<int>(rows.rows.size());
    medians.median[p] = medianOfRows(rows.rows, st.features.size());
    medians.threshold[p] = CentreMedians::kEveryFrame;
    if (rows.rows.size() >= static_cast<size_t>(kMaxCentreFrames)) {
      medians.threshold[p] = 0;
      for (int64_t id : rows.frameIds) medians.threshold[p] = std::max(medians.threshold[p], centreHash(id));
    }
    writeMedian(db_, static_cast<Phoneme>(p), medians.samples[p], medians.threshold[p], medians.median[p]);
  }
  const std::vector<FeatureDiscrimination> w = st.discrimination();
  insertWeights(db_, w);
  insertDistances(db_, visemeDistances(medians, w));
  writeStatistics(db_, st);
}

}  // namespace thead::core::catalog
