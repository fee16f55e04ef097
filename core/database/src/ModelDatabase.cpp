#include "thead/database/ModelDatabase.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include <fcntl.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "BlockCoding.h"
#include "Catalog.h"
#include "FrameBlocks.h"
#include "SampleBlocks.h"
#include "Sqlite.h"
#include "thead/base/Error.h"
#include "thead/base/JsonFields.h"
#include "thead/base/Text.h"
#include "thead/database/ModelMasks.h"
#include "thead/phonetics/VisemeHierarchy.h"
#include "thead/samples/AlphaMask.h"
#include "thead/session/Session.h"

namespace thead::core {

namespace fs = std::filesystem;

FrameRange FrameRange::parse(const std::string& text) {
  FrameRange r;
  try {
    const size_t dash = text.find('-');
    r.first = std::stoll(text.substr(0, dash));
    r.last = dash == std::string::npos ? r.first : std::stoll(text.substr(dash + 1));
  } catch (const std::exception&) {
    throw DataError("a frame range is \"A-B\" or \"A\" (frame numbers), not \"" + text + "\"");
  }
  if (r.first < 0 || r.last < r.first) throw DataError("the frame range \"" + text + "\" is empty or negative");
  return r;
}

namespace {

/// A memory-mapped sample archive.
struct MappedFile {
  const uint8_t* data = nullptr;
  size_t size = 0;
  MappedFile() = default;
  explicit MappedFile(const fs::path& path) {
    int fd = ::open(path.c_str(), O_RDONLY);
    if (fd < 0) throw IoError("cannot open the sample archive", ErrorContext::inFile(path));
    struct stat st {};
    ::fstat(fd, &st);
    size = static_cast<size_t>(st.st_size);
    if (size) {
      void* p = ::mmap(nullptr, size, PROT_READ, MAP_SHARED, fd, 0);
      if (p == MAP_FAILED) {
        ::close(fd);
        throw IoError("cannot map the sample archive", ErrorContext::inFile(path));
      }
      data = static_cast<const uint8_t*>(p);
    }
    ::close(fd);
  }
  ~MappedFile() {
    if (data) ::munmap(const_cast<uint8_t*>(data), size);
  }
  MappedFile(const MappedFile&) = delete;
};

/// The largest side of a part's picture, pixels (a frame of 8K video). Default 8192.
constexpr int kMaxPartSide = 8192;

/// A part's sample index, read a sentence's block at a time as its samples are first asked for.
struct PartIndex {
  struct Block {
    int64_t lastFrame = 0;
    std::vector<catalog::SampleRow> rows;  // by ordinal (and frame id)
  };
  struct Place {
    Block* block = nullptr;
    size_t row = 0;
  };
  const ModelPart* part = nullptr;
  std::map<int64_t, Block> blocks;     // by first frame id
  std::unordered_set<int64_t> absent;  // frame ids asked for that have no sample
  std::unique_ptr<MappedFile> archive;
  std::unique_ptr<SampleDecoder> decoder;
  Place last;  // the sample decoded last

  static std::optional<Place> rowOf(Block& b, int64_t frameId) {
    auto it = std::lower_bound(b.rows.begin(), b.rows.end(), frameId,
                               [](const catalog::SampleRow& r, int64_t id) { return r.frameId < id; });
    if (it == b.rows.end() || it->frameId != frameId) return std::nullopt;
    return Place{&b, static_cast<size_t>(it - b.rows.begin())};
  }
};

/// The sentences an edit changes frames or labels of (none for a mask).
std::vector<std::string> editedSentences(const std::string& op, const nlohmann::json& params) {
  std::vector<std::string> out;
  if (op == "move-boundaries") {
    for (const auto& m : params.at("moves")) {
      const std::string s = m.at("sentence");
      if (std::find(out.begin(), out.end(), s) == out.end()) out.push_back(s);
    }
  } else if (op == "discard" || op == "restore" || op == "move-boundary") {
    out.push_back(params.at("sentence").get<std::string>());
  }
  return out;
}

std::string describeRange(const std::string& s, FrameRange r) {
  return s + " frames " + std::to_string(r.first) + (r.last != r.first ? "-" + std::to_string(r.last) : "");
}

}  // namespace

struct ModelDatabase::Impl {
  fs::path dir;
  sql::Database db;
  std::vector<ModelPart> parts;
  mutable std::map<std::string, PartIndex> index;
  mutable int64_t dataVersion = -1;    // the catalog's data_version when changedElsewhere() last looked
  std::vector<int64_t> own;            // history ids of the edits made (or redone) through this database
  catalog::CentreRowCache centreRows;  // the chosen centre rows, kept between this connection's edits
  Impl(fs::path d, sql::Database&& database) : dir(std::move(d)), db(std::move(database)) {
    dataVersion = db.dataVersion();
  }

  /// Takes back one history entry's edit (its operation, parameters and undo record) inside
  /// the caller's transaction. Throws DataError for an operation it does not know.
  void undoEntry(const std::string& op, const nlohmann::json& params, const nlohmann::json& undo, EditResult& r);

  void loadParts() {
    parts.clear();
    auto q = db.prepare(
        "SELECT name, normalized, width, height, px_per_mm, origin_x, origin_y, offset_x, offset_y, chroma444, "
        "samples, bytes, pca_components, pca_variance, mean_psnr, min_psnr, codec FROM parts ORDER BY rowid");
    while (q.step()) {
      ModelPart p;
      p.name = q.text(0);
      p.normalized = q.integer(1) != 0;
      p.view.part = p.name;
      p.view.width = static_cast<int>(q.integer(2));
      p.view.height = static_cast<int>(q.integer(3));
      p.view.pxPerMm = q.real(4);
      p.view.originMm = {q.real(5), q.real(6)};
      p.view.offsetMm = {q.real(7), q.real(8)};
      p.chroma444 = q.integer(9) != 0;
      p.samples = q.integer(10);
      p.archiveBytes = q.integer(11);
      p.pcaComponents = static_cast<int>(q.integer(12));
      p.pcaVariance = q.real(13);
      p.meanPsnr = q.real(14);
      p.minPsnr = q.real(15);
      p.codec = parseSampleCodec(q.text(16));
      // A part's picture is a face's feature, at most a frame: a damaged row must not make the
      // decoder ask for gigabytes.
      if (p.view.width < 2 || p.view.height < 2 || p.view.width > kMaxPartSide || p.view.height > kMaxPartSide ||
          !(p.view.pxPerMm > 0 && p.view.pxPerMm < 1000) || p.samples < 0)
        throw DataError("the catalog's row of part \"" + p.name + "\" is damaged (size " +
                            std::to_string(p.view.width) + "x" + std::to_string(p.view.height) + ")",
                        ErrorContext::inFile(db.path()));
      parts.push_back(p);
    }
  }

  PartIndex& partIndex(const std::string& name) const {
    auto it = index.find(name);
    if (it != index.end()) return it->second;
    const ModelPart* mp = nullptr;
    for (const auto& p : parts)
      if (p.name == name) mp = &p;
    if (!mp) throw DataError("the model has no part \"" + name + "\"");
    auto archive = std::make_unique<MappedFile>(dir / "parts" / (name + ".samples"));
    PartIndex& pi = index[name];
    pi.part = mp;
    pi.archive = std::move(archive);
    pi.decoder = std::make_unique<SampleDecoder>(mp->view.width, mp->view.height, mp->codec);
    return pi;
  }

  /// Where a part's sample of a frame is in its index (its sentence's block read if it is not
  /// yet); nullopt when the frame has none.
  std::optional<PartIndex::Place> sampleAt(const std::string& name, int64_t frameId) const {
    PartIndex& pi = partIndex(name);
    auto it = pi.blocks.upper_bound(frameId);
    if (it != pi.blocks.begin() && frameId <= std::prev(it)->second.lastFrame)
      return PartIndex::rowOf(std::prev(it)->second, frameId);
    if (pi.absent.count(frameId)) return std::nullopt;
    std::optional<catalog::BlockRead> read =
        catalog::readSampleBlockOf(const_cast<sql::Database&>(db), name, frameId, false);
    auto [at, added] = read ? pi.blocks.try_emplace(read->place.firstFrame) : std::pair{pi.blocks.end(), false};
    if (!added) {  // no block holds it (or a damaged catalog's blocks overlap)
      pi.absent.insert(frameId);
      return std::nullopt;
    }
    const int64_t archiveSize = static_cast<int64_t>(pi.archive->size);
    for (const auto& r : read->rows)
      if (r.offset > archiveSize || r.size > archiveSize - r.offset) {
        pi.blocks.erase(at);
        throw DataError("the sample archive of \"" + name + "\" is shorter than its index (truncated copy?)",
                        ErrorContext::inFile(dir / "parts" / (name + ".samples")));
      }
    at->second.lastFrame = read->place.lastFrame;
    at->second.rows = std::move(read->rows);
    return PartIndex::rowOf(at->second, frameId);
  }

  int64_t addHistory(const std::string& op, const std::string& description, const nlohmann::json& params,
                     const nlohmann::json& undo) {
    db.exec("UPDATE history SET undone = 2 WHERE undone = 1");  // a new edit drops the redo stack
    auto q = db.prepare("INSERT INTO history(time, operation, description, params, undo) VALUES (?, ?, ?, ?, ?)");
    q.bind(1, utcNow()).bind(2, op).bind(3, description).bind(4, params.dump()).bind(5, undo.dump()).run();
    own.push_back(db.lastInsertId());
    return own.back();
  }

  /// The history entry undo() (undone = 0, the latest) or redo() (undone = 1, the earliest)
  /// takes: among this database's own edits first, else among all.
  sql::Statement stepEntry(bool undoing) {
    if (!own.empty()) {
      sql::Statement q = db.prepare(stepQuery(undoing, true));
      if (q.step()) return q;
    }
    sql::Statement q = db.prepare(stepQuery(undoing, false));
    q.step();
    return q;
  }
  std::string stepQuery(bool undoing, bool ownOnly) const {
    std::string sql = "SELECT id, operation, description, params, undo FROM history WHERE undone = ";
    sql += undoing ? "0" : "1";
    if (ownOnly) {
      sql += " AND id IN (";
      for (size_t i = 0; i < own.size(); ++i) sql += (i ? "," : "") + std::to_string(own[i]);
      sql += ")";
    }
    return sql + (undoing ? " ORDER BY id DESC LIMIT 1" : " ORDER BY id ASC LIMIT 1");
  }

  /// Sets the discard state of a sentence's frames in a range; returns the previous states.
  nlohmann::json setDiscarded(const std::string& sentence, FrameRange r, bool discarded, const std::string& reason,
                              int64_t* changed) {
    nlohmann::json before = nlohmann::json::array();
    catalog::FrameBlockReader reader(db);
    const std::vector<catalog::FrameRow> rows = reader.sentence(sentence, false);
    if (!rows.empty()) {
      const std::map<int64_t, std::string> discards = catalog::readDiscards(db, rows.front().id, rows.back().id);
      for (const catalog::FrameRow& f : rows) {
        if (f.frame < r.first || f.frame > r.last) continue;
        auto it = discards.find(f.id);
        before.push_back({f.id, it != discards.end() ? 1 : 0, it != discards.end() ? it->second : std::string()});
        setDiscard(f.id, discarded, reason);
      }
      catalog::refreshCentreFrames(db, rows);
    }
    *changed = static_cast<int64_t>(before.size());
    return before;
  }

  /// A frame's discard state: kept, or discarded for a reason.
  void setDiscard(int64_t id, bool discarded, const std::string& reason) {
    auto u = db.prepare(discarded ? "INSERT OR REPLACE INTO discards(id, reason) VALUES (?, ?)"
                                  : "DELETE FROM discards WHERE id = ?");
    u.bind(1, id);
    if (discarded) u.bind(2, reason);
    u.run();
  }

  void restoreStates(const nlohmann::json& states) {
    std::set<std::string> sentences;
    catalog::FrameBlockReader reader(db);
    for (const auto& s : states) {
      const int64_t id = jsonWhole<int64_t>(s.at(0));
      setDiscard(id, jsonWhole<int64_t>(s.at(1)) != 0, s.at(2).get<std::string>());
      std::string sentence;
      if (reader.find(id, &sentence)) sentences.insert(sentence);
    }
    for (const std::string& sentence : sentences) catalog::refreshCentreFrames(db, reader.sentence(sentence, false));
  }

  void checkSentence(const std::string& sentence) {
    auto q = db.prepare("SELECT 1 FROM sentences WHERE id = ?");
    q.bind(1, sentence);
    if (!q.step()) throw DataError("the model has no sentence \"" + sentence + "\"");
  }

  /// Moves a boundary; returns the old time. Throws DataError for an index or time out of range.
  double setBoundary(const std::string& sentence, int index, double time) {
    auto q = db.prepare("SELECT idx, begin_us, end_us FROM segments WHERE sentence = ? AND idx IN (?, ?) ORDER BY idx");
    q.bind(1, sentence).bind(2, index).bind(3, index + 1);
    std::vector<std::array<double, 2>> seg;
    while (q.step()) seg.push_back({catalog::segmentSeconds(q.integer(1)), catalog::segmentSeconds(q.integer(2))});
    if (seg.size() != 2)
      throw DataError("sentence \"" + sentence + "\" has no boundary " + std::to_string(index) + " (between segments " +
                      std::to_string(index) + " and " + std::to_string(index + 1) + ")");
    if (seg[0][1] != seg[1][0])
      throw DataError("segments " + std::to_string(index) + " and " + std::to_string(index + 1) + " of \"" + sentence +
                      "\" do not touch");
    const double minDur = 0.005;
    if (!(time > seg[0][0] + minDur && time < seg[1][1] - minDur))
      throw DataError("the new boundary time must lie inside the two segments (" + std::to_string(seg[0][0]) + " to " +
                      std::to_string(seg[1][1]) + " s)");
    auto u1 = db.prepare("UPDATE segments SET end_us = ? WHERE sentence = ? AND idx = ?");
    u1.bind(1, catalog::segmentMicros(time)).bind(2, sentence).bind(3, index).run();
    auto u2 = db.prepare("UPDATE segments SET begin_us = ? WHERE sentence = ? AND idx = ?");
    u2.bind(1, catalog::segmentMicros(time)).bind(2, sentence).bind(3, index + 1).run();
    catalog::relabelSentence(db, sentence);
    return seg[0][1];
  }

  /// A part's row of the masks table as JSON ({part, inner, outer, png}); null when it has none.
  nlohmann::json maskRow(const std::string& part) {
    auto q = db.prepare("SELECT inner_contour, outer_contour, png FROM masks WHERE part = ?");
    q.bind(1, part);
    if (!q.step()) return nullptr;
    try {
      return {{"part", part},
              {"inner", nlohmann::json::parse(q.text(0))},
              {"outer", nlohmann::json::parse(q.text(1))},
              {"png", q.text(2)}};
    } catch (const nlohmann::json::exception& e) {
      throw DataError("the " + part + " mask's contours in the catalog are malformed: " + e.what(),
                      ErrorContext::inFile(db.path()));
    }
  }

  void writeMaskRow(const nlohmann::json& row) {
    auto q = db.prepare("INSERT OR REPLACE INTO masks(part, inner_contour, outer_contour, png) VALUES (?, ?, ?, ?)");
    q.bind(1, row.at("part").get<std::string>())
        .bind(2, row.at("inner").dump())
        .bind(3, row.at("outer").dump())
        .bind(4, row.at("png").get<std::string>())
        .run();
  }

  /// Saves a mask row (params of "set-mask": part, inner, outer, png) as an edit.
  EditResult editMask(const nlohmann::json& params) {
    sql::Transaction t(db);
    nlohmann::json undo;
    EditResult r = apply("set-mask", params, &undo);
    r.historyId = addHistory("set-mask", r.description, params, undo);
    t.commit();
    return r;
  }

  /// Applies an operation's parameters (forward).
  EditResult apply(const std::string& op, const nlohmann::json& p, nlohmann::json* undo) {
    EditResult r;
    if (op == "set-mask") {
      *undo = maskRow(p.at("part"));
      writeMaskRow(p);
      r.description = p.value("description", "new " + p.at("part").get<std::string>() + " mask");
      return r;
    }
    if (op == "move-boundaries") {
      *undo = nlohmann::json::array();
      for (const auto& m : p.at("moves")) {
        const std::string sen = m.at("sentence");
        checkSentence(sen);
        const double old = setBoundary(sen, jsonWhole<int>(m.at("index")), m.at("time").get<double>());
        undo->push_back({{"sentence", sen}, {"index", m.at("index")}, {"time", old}});
      }
      r.framesChanged = static_cast<int64_t>(undo->size());
      r.description = p.value("description", "move " + std::to_string(undo->size()) + " boundaries");
      return r;
    }
    const std::string s = p.at("sentence");
    if (op == "discard" || op == "restore") {
      FrameRange fr{jsonWhole<int64_t>(p.at("first")), jsonWhole<int64_t>(p.at("last"))};
      *undo = setDiscarded(s, fr, op == "discard", p.value("reason", ""), &r.framesChanged);
      r.description = op == "discard" ? "discard " + describeRange(s, fr) + ": " + p.value("reason", "")
                                      : "restore " + describeRange(s, fr);
    } else if (op == "move-boundary") {
      double old = setBoundary(s, jsonWhole<int>(p.at("index")), p.at("time").get<double>());
      *undo = {{"time", old}};
      char b[160];
      std::snprintf(b, sizeof b, "move boundary %d of %s from %.3f to %.3f s", jsonWhole<int>(p.at("index")), s.c_str(),
                    old, p.at("time").get<double>());
      r.description = b;
      r.framesChanged = 1;
    } else {
      throw DataError("unknown edit \"" + op + "\" in the history");
    }
    return r;
  }

  EditResult edit(const std::string& op, const nlohmann::json& params) {
    sql::Transaction t(db);
    checkSentence(params.at("sentence"));
    nlohmann::json undo;
    catalog::DerivedUpdate derived(db, editedSentences(op, params), &centreRows);
    EditResult r = apply(op, params, &undo);
    derived.apply();
    r.historyId = addHistory(op, r.description, params, undo);
    t.commit();
    centreRows.committed();
    return r;
  }
};

ModelDatabase::ModelDatabase(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ModelDatabase::ModelDatabase(ModelDatabase&&) noexcept = default;
ModelDatabase::~ModelDatabase() = default;

ModelDatabase ModelDatabase::open(const fs::path& dir) {
  const fs::path manifest = dir / kManifestName;
  if (!fs::exists(manifest))
    throw IoError("not a model folder (no " + std::string(kManifestName) + "; build one with thead build-db)",
                  ErrorContext::inFile(manifest));
  try {
    auto j = nlohmann::json::parse(readTextFile(manifest).utf8);
    if (!jsonFormatIs(j, "thead-model")) throw DataError("not a talent model manifest", ErrorContext::inFile(manifest));
    int v = jsonWholeOr<int>(j, "version", 0);
    if (v != kVersion)
      throw DataError(
          "model of version " + std::to_string(v) + "; this program reads version " + std::to_string(kVersion) +
              (v > kVersion ? " (use a newer thead)" : " (upgrade it: thead db upgrade " + dir.string() + ")"),
          ErrorContext::inFile(manifest));
  } catch (const nlohmann::json::exception& e) {
    throw DataError(std::string("malformed model manifest: ") + e.what(), ErrorContext::inFile(manifest));
  }
  const fs::path cat = dir / kCatalogName;
  if (!fs::exists(cat)) throw IoError("the model has no catalog", ErrorContext::inFile(cat));
  auto impl = std::make_unique<Impl>(dir, sql::Database(cat, false));
  {
    auto q = impl->db.prepare("SELECT value FROM meta WHERE key = 'version'");
    if (!q.step() || q.text(0) != std::to_string(kVersion))
      throw DataError(
          "the catalog is of another version than its manifest (an upgrade cut short? run thead db "
          "upgrade " +
              dir.string() + " again)",
          ErrorContext::inFile(cat));
  }
  impl->loadParts();
  return ModelDatabase(std::move(impl));
}

const fs::path& ModelDatabase::dir() const { return impl_->dir; }
const std::vector<ModelPart>& ModelDatabase::parts() const { return impl_->parts; }
const ModelPart& ModelDatabase::part(const std::string& name) const {
  for (const auto& p : impl_->parts)
    if (p.name == name) return p;
  throw DataError("the model has no part \"" + name + "\"");
}

namespace {

ModelFrame modelFrame(const std::string& sentence, const catalog::FrameRow& r,
                      const std::map<int64_t, std::string>& discards) {
  using namespace catalog;
  ModelFrame f;
  f.id = r.id;
  f.sentence = sentence;
  f.frame = r.frame;
  f.time = r.time;
  f.pose.rotationDeg = {r.values[kRx], r.values[kRy], r.values[kRz]};
  f.pose.translationMm = {r.values[kTx], r.values[kTy], r.values[kTz]};
  f.mouthWidthMm = r.values[kMouthWidth], f.upperLipMm = r.values[kUpperLip], f.lowerLipMm = r.values[kLowerLip];
  f.openingMm = r.values[kOpening], f.eyeHeightMm = r.values[kEyeHeight];
  f.phoneme = r.phoneme, f.previous = r.previous, f.next = r.next;
  f.segmentPosition = r.segmentPosition;
  f.atCentre = r.atCentre;
  auto it = discards.find(r.id);
  f.discarded = it != discards.end();
  if (f.discarded) f.reason = it->second;
  return f;
}

}  // namespace

std::vector<ModelFrame> ModelDatabase::frames(const std::string& sentence) const {
  std::vector<ModelFrame> out;
  auto& db = impl_->db;
  if (!sentence.empty()) {
    catalog::FrameBlockReader reader(db);
    const std::vector<catalog::FrameRow>& rows = reader.sentence(sentence);
    if (rows.empty()) return out;
    const std::map<int64_t, std::string> discards = catalog::readDiscards(db, rows.front().id, rows.back().id);
    for (const auto& r : rows) out.push_back(modelFrame(sentence, r, discards));
    return out;
  }
  {
    auto q = db.prepare("SELECT COALESCE(SUM(frames), 0) FROM frame_blocks");
    q.step();
    out.reserve(static_cast<size_t>(std::clamp<int64_t>(q.integer(0), 0, int64_t(1) << 28)));
  }
  const std::map<int64_t, std::string> discards = catalog::readDiscards(db, 0, catalog::kMaxId);
  catalog::forEachFrameBlock(
      db, true, [&](const std::string& s, const catalog::FramePlace&, std::vector<catalog::FrameRow>& rows) {
        for (const auto& r : rows) out.push_back(modelFrame(s, r, discards));
      });
  return out;
}

LabelledFeatures ModelDatabase::labelledFeatures(const std::string& part) const {
  return catalog::loadFeatures(impl_->db, part);
}

std::vector<FeatureDiscrimination> ModelDatabase::featureWeights() const {
  std::vector<FeatureDiscrimination> out;
  auto q = impl_->db.prepare("SELECT name, overlap, weight, mean, stddev FROM feature_weights ORDER BY idx");
  while (q.step()) out.push_back({q.text(0), q.real(1), q.real(2), q.real(3), q.real(4)});
  return out;
}

VisemeDistanceMatrix ModelDatabase::visemeDistanceMatrix() const {
  VisemeDistanceMatrix m;
  for (auto& r : m.d) r.fill(1.f);
  auto q = impl_->db.prepare("SELECT a, b, distance FROM viseme_distance");
  while (q.step()) {
    auto a = phonemeFromName(q.text(0)), b = phonemeFromName(q.text(1));
    if (a && b) m.d[index(*a)][index(*b)] = static_cast<float>(q.real(2));
  }
  auto c = impl_->db.prepare("SELECT phoneme, COUNT(*) FROM centre_frames GROUP BY phoneme");
  while (c.step())
    if (auto p = phonemeFromName(c.text(0))) m.samples[index(*p)] = static_cast<int>(c.integer(1));
  return m;
}

std::vector<int64_t> ModelDatabase::candidates(Phoneme viseme) const {
  const int level = catalog::visemeLevel(impl_->db);
  std::vector<int64_t> out;
  const VisemeHierarchy& vh = VisemeHierarchy::builtin();
  const std::string wanted(vh.className(std::clamp(level, 0, vh.levelCount() - 1), viseme));
  std::array<bool, kPhonemeCount> inClass{};
  for (int p = 0; p < kPhonemeCount; ++p)
    inClass[p] = vh.className(std::clamp(level, 0, vh.levelCount() - 1), static_cast<Phoneme>(p)) == wanted;
  const std::map<int64_t, std::string> discards = catalog::readDiscards(impl_->db, 0, catalog::kMaxId);
  catalog::forEachFrameBlock(impl_->db, false,
                             [&](const std::string&, const catalog::FramePlace&, std::vector<catalog::FrameRow>& rows) {
                               for (const auto& r : rows)
                                 if (inClass[index(r.phoneme)] && !discards.count(r.id)) out.push_back(r.id);
                             });
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::pair<std::string, TimeRange>> ModelDatabase::segments(const std::string& sentence) const {
  std::vector<std::pair<std::string, TimeRange>> out;
  auto q = impl_->db.prepare("SELECT phoneme, begin_us, end_us FROM segments WHERE sentence = ? ORDER BY idx");
  q.bind(1, sentence);
  while (q.step())
    out.push_back({q.text(0), TimeRange{Seconds(catalog::segmentSeconds(q.integer(1))),
                                        Seconds(catalog::segmentSeconds(q.integer(2)))}});
  return out;
}

std::optional<cv::Mat> ModelDatabase::sample(const std::string& part, int64_t frameId) const {
  const std::optional<PartIndex::Place> at = impl_->sampleAt(part, frameId);
  if (!at) return std::nullopt;
  PartIndex& pi = impl_->partIndex(part);
  const auto& rows = at->block->rows;
  const catalog::SampleRow& e = rows[at->row];
  auto span = [&](size_t o) {
    return std::span<const uint8_t>(pi.archive->data + rows[o].offset, static_cast<size_t>(rows[o].size));
  };
  cv::Mat img;
  if (pi.last.block == at->block && pi.last.row + 1 == at->row && rows[pi.last.row].keyOrdinal == e.keyOrdinal) {
    img = pi.decoder->decodeNext(span(at->row));
  } else {
    std::vector<std::span<const uint8_t>> run;
    for (size_t o = at->row - static_cast<size_t>(e.ordinal - e.keyOrdinal); o <= at->row; ++o) run.push_back(span(o));
    img = pi.decoder->decodeRun(run);
  }
  pi.last = *at;
  return img;
}

std::vector<ExpressionSegment> ModelDatabase::expressions() const {
  std::vector<ExpressionSegment> out;
  auto t = impl_->db.prepare("SELECT COUNT(*) FROM sqlite_master WHERE type = 'table' AND name = 'expressions'");
  if (!t.step() || t.integer(0) == 0) return out;
  auto q = impl_->db.prepare("SELECT part, name, sentence, duration_s FROM expressions ORDER BY part, name, sentence");
  while (q.step()) out.push_back({q.text(0), q.text(1), q.text(2), q.real(3)});
  return out;
}

std::map<int64_t, std::vector<float>> ModelDatabase::acoustics() const {
  std::map<int64_t, std::vector<float>> out;
  auto q = impl_->db.prepare("SELECT sentence, first_frame, data FROM acoustic_blocks");
  std::vector<int64_t> ids;
  std::vector<std::vector<float>> vectors;
  while (q.step()) {
    int bytes = 0;
    const void* data = q.blob(2, &bytes);
    ids.clear(), vectors.clear();
    catalog::decodeAcoustics(data, static_cast<size_t>(bytes), q.integer(1), ids, vectors, impl_->db.path(),
                             "acoustic block of sentence " + q.text(0));
    for (size_t i = 0; i < ids.size(); ++i) out.emplace_hint(out.end(), ids[i], std::move(vectors[i]));
  }
  return out;
}

void ModelDatabase::setAcoustics(const std::map<int64_t, std::vector<float>>& acoustics) {
  sql::Transaction tx(impl_->db);
  impl_->db.exec("DELETE FROM acoustic_blocks");
  catalog::FrameBlockReader frames(impl_->db);
  std::map<std::string, std::pair<std::vector<int64_t>, std::vector<std::vector<float>>>> bySentence;
  for (const auto& [id, v] : acoustics) {
    std::string sentence;
    if (!frames.find(id, &sentence))
      throw DataError("the model has no frame " + std::to_string(id) + " to give acoustics to",
                      ErrorContext::inFile(impl_->db.path()));
    auto& [ids, vectors] = bySentence[sentence];
    if (!vectors.empty() && vectors.front().size() != v.size())
      throw DataError("the acoustic vectors of a sentence differ in length", ErrorContext::inFile(impl_->db.path()));
    ids.push_back(id), vectors.push_back(v);
  }
  for (const auto& [sentence, rows] : bySentence)
    catalog::writeAcousticBlock(impl_->db, sentence, rows.first, rows.second);
  tx.commit();
}

std::vector<ModelSentence> ModelDatabase::sentences() const {
  std::vector<ModelSentence> out;
  auto q = impl_->db.prepare("SELECT id, transcript, frames, fps FROM sentences ORDER BY ord");
  while (q.step()) out.push_back({q.text(0), q.text(1), q.integer(2), q.real(3)});
  return out;
}

std::optional<cv::Point> ModelDatabase::sampleOrigin(const std::string& part, int64_t frameId) const {
  const std::optional<PartIndex::Place> at = impl_->sampleAt(part, frameId);
  if (!at || impl_->partIndex(part).part->normalized) return std::nullopt;
  const catalog::SampleRow& r = at->block->rows[at->row];
  return cv::Point(r.cropX, r.cropY);
}

CameraIntrinsics ModelDatabase::camera() const {
  auto q = impl_->db.prepare("SELECT value FROM meta WHERE key = 'camera'");
  if (!q.step())
    throw DataError("the model names no camera (built by an older version: build it again)",
                    ErrorContext::inFile(impl_->db.path()));
  nlohmann::json j = nlohmann::json::parse(q.text(0), nullptr, false);
  CameraIntrinsics c;
  try {
    if (j.is_discarded() || !j.is_object() || !j.contains("fx")) throw DataError("");
    c.fx = j.at("fx").get<double>(), c.fy = j.at("fy").get<double>(), c.cx = j.at("cx").get<double>(),
    c.cy = j.at("cy").get<double>();
    if (!(c.fx > 0 && c.fy > 0 && std::abs(c.cx) < 1e6 && std::abs(c.cy) < 1e6)) throw DataError("");
    // Models built before the size was stored: the principal point at the image centre.
    c.width = j.contains("width") ? jsonWhole<int>(j.at("width")) : static_cast<int>(std::lround(2 * c.cx + 1));
    c.height = j.contains("height") ? jsonWhole<int>(j.at("height")) : static_cast<int>(std::lround(2 * c.cy + 1));
  } catch (const std::exception&) {  // nlohmann's exceptions and the checks above
    throw DataError("the model's camera is not readable", ErrorContext::inFile(impl_->db.path()));
  }
  return c;
}

namespace {

// A contour column: the array of its points ([x, y] mm), or for a smooth curve
// {"curve": "smooth", "points": [...]}.
std::vector<glm::dvec2> contourFromJson(const nlohmann::json& a, bool* smooth) {
  const nlohmann::json& points = a.is_object() ? a.at("points") : a;
  if (a.is_object()) *smooth = a.at("curve").get<std::string>() == "smooth";
  if (!points.is_array()) throw DataError("a mask contour of the catalog is not a list of points");
  std::vector<glm::dvec2> out;
  for (const auto& p : points) out.push_back({p.at(0).get<double>(), p.at(1).get<double>()});
  return out;
}

nlohmann::json contourToJson(const std::vector<glm::dvec2>& poly, bool smooth) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& q : poly) a.push_back({q.x, q.y});
  if (!smooth) return a;
  return {{"curve", "smooth"}, {"points", a}};
}

/// Writes an 8-bit alpha image as MODEL/masks/PART-N.png (N: not used yet) and returns its
/// model-relative path.
std::string writeMaskImage(const fs::path& dir, const std::string& part, const cv::Mat& alpha8) {
  fs::create_directories(dir / "masks");
  for (int n = 1;; ++n) {
    const std::string rel = "masks/" + part + "-" + std::to_string(n) + ".png";
    if (fs::exists(dir / rel)) continue;
    const fs::path tmp = dir / (rel + ".partial.png");
    bool written = false;
    try {
      written = cv::imwrite(tmp.string(), alpha8);
    } catch (const cv::Exception&) {
    }
    if (!written) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw IoError("can't write the mask image (is the disk full?)", ErrorContext::inFile(dir / rel));
    }
    fs::rename(tmp, dir / rel);
    return rel;
  }
}

}  // namespace

std::vector<ModelMask> ModelDatabase::masks() const {
  std::vector<ModelMask> out;
  auto q = impl_->db.prepare("SELECT part FROM masks ORDER BY rowid");
  std::vector<std::string> names;
  while (q.step()) names.push_back(q.text(0));
  for (const auto& n : names)
    if (auto m = mask(n)) out.push_back(std::move(*m));
  return out;
}

std::optional<ModelMask> ModelDatabase::mask(const std::string& part) const {
  const nlohmann::json row = impl_->maskRow(part);
  if (row.is_null()) return std::nullopt;
  ModelMask m;
  m.part = part;
  try {
    m.contours.inner = contourFromJson(row.at("inner"), &m.contours.smooth);
    m.contours.outer = contourFromJson(row.at("outer"), &m.contours.smooth);
  } catch (const nlohmann::json::exception& e) {
    throw DataError("the " + part + " mask's contours in the catalog are malformed: " + e.what(),
                    ErrorContext::inFile(impl_->dir / kCatalogName));
  }
  m.painted = m.contours.inner.empty();
  // The mask image: a file of the model's masks folder, never a path out of the model.
  const fs::path png = row.at("png").get<std::string>();
  bool inside = !png.empty() && png.is_relative() && *png.begin() == "masks";
  for (const auto& c : png) inside = inside && c != "..";
  if (!inside)
    throw DataError("the " + part + " mask's image \"" + png.string() + "\" is not in the model's masks folder",
                    ErrorContext::inFile(impl_->dir / kCatalogName));
  m.png = impl_->dir / png;
  return m;
}

cv::Mat ModelDatabase::maskAlpha(const std::string& part) const {
  const ModelPart& p = maskablePart(*this, part);
  const auto m = mask(part);
  // No row: the build's image (models built before masks were rows), else opaque.
  const fs::path png = m ? m->png : impl_->dir / "masks" / (part + ".png");
  if (!m && !fs::exists(png)) return cv::Mat(p.view.height, p.view.width, CV_32F, cv::Scalar(1.0f));
  const cv::Mat grey = cv::imread(png.string(), cv::IMREAD_GRAYSCALE);
  if (grey.empty()) throw IoError("can't read the mask image", ErrorContext::inFile(png));
  if (grey.cols != p.view.width || grey.rows != p.view.height)
    throw DataError("the mask image is " + std::to_string(grey.cols) + "x" + std::to_string(grey.rows) + ", the " +
                        part + "'s view " + std::to_string(p.view.width) + "x" + std::to_string(p.view.height),
                    ErrorContext::inFile(m->png));
  cv::Mat a;
  grey.convertTo(a, CV_32F, 1.0 / 255);
  return a;
}

EditResult ModelDatabase::setMask(const std::string& part, const PartContours& contours,
                                  const std::string& description) {
  const ModelPart& p = maskablePart(*this, part);
  if (const auto problem = contourProblem(contours)) throw DataError("the " + part + " mask: " + *problem);
  const std::string png = writeMaskImage(impl_->dir, part, alphaMask8(partAlpha(contours, p.view)));
  nlohmann::json params = {{"part", part},
                           {"inner", contourToJson(contours.inner, contours.smooth)},
                           {"outer", contourToJson(contours.outer, contours.smooth)},
                           {"png", png},
                           {"description", description.empty() ? "new " + part + " mask contours" : description}};
  try {
    return impl_->editMask(params);
  } catch (...) {
    fs::remove(impl_->dir / png);  // nothing changed: no new image either
    throw;
  }
}

EditResult ModelDatabase::importMask(const std::string& part, const cv::Mat& alpha, const std::string& source) {
  const ModelPart& p = maskablePart(*this, part);
  if (alpha.empty()) throw DataError("the imported " + part + " mask is an empty image");
  if (alpha.cols != p.view.width || alpha.rows != p.view.height)
    throw DataError("the imported mask is " + std::to_string(alpha.cols) + "x" + std::to_string(alpha.rows) + ", the " +
                    part + "'s view " + std::to_string(p.view.width) + "x" + std::to_string(p.view.height) +
                    ": paint it on an exported mask of the part");
  cv::Mat first = alpha;
  if (alpha.channels() > 1) cv::extractChannel(alpha, first, alpha.channels() == 4 ? 3 : 0);  // RGBA: its alpha
  cv::Mat a8;
  if (first.depth() == CV_16U)
    first.convertTo(a8, CV_8U, 1.0 / 257);
  else if (first.depth() == CV_32F)
    first.convertTo(a8, CV_8U, 255.0);
  else
    first.convertTo(a8, CV_8U);
  const std::string png = writeMaskImage(impl_->dir, part, a8);
  nlohmann::json params = {{"part", part},
                           {"inner", nlohmann::json::array()},
                           {"outer", nlohmann::json::array()},
                           {"png", png},
                           {"description", "the " + part + " mask painted in " + source}};
  try {
    return impl_->editMask(params);
  } catch (...) {
    fs::remove(impl_->dir / png);
    throw;
  }
}

bool ModelDatabase::changedElsewhere() const {
  const int64_t v = impl_->db.dataVersion();
  const bool changed = v != impl_->dataVersion;
  impl_->dataVersion = v;
  return changed;
}

std::optional<int64_t> ModelDatabase::changeToken() const {
  auto t = impl_->db.prepare("SELECT 1 FROM sqlite_schema WHERE type = 'table' AND name = 'catalog_change'");
  if (!t.step()) return std::nullopt;
  auto q = impl_->db.prepare("SELECT token FROM catalog_change WHERE id = 1");
  if (!q.step()) return std::nullopt;
  return q.integer(0);
}

namespace {
/// SQLite's integrity and foreign-key checks on one connection; an error reading is a problem.
std::vector<std::string> integrityProblems(sql::Database& db) {
  std::vector<std::string> problems;
  try {
    auto q = db.prepare("PRAGMA integrity_check");
    while (q.step())
      if (q.text(0) != "ok") problems.push_back(q.text(0));
    auto fk = db.prepare("PRAGMA foreign_key_check");
    while (fk.step())
      problems.push_back("table " + fk.text(0) + " row " + std::to_string(fk.integer(1)) +
                         ": refers to a missing row of " + fk.text(2));
  } catch (const IoError& e) {
    problems.push_back(e.what());
  }
  return problems;
}
}  // namespace

std::vector<std::string> ModelDatabase::checkIntegrity() const { return integrityProblems(impl_->db); }

std::vector<std::string> ModelDatabase::checkCatalog(const fs::path& dir) {
  const fs::path cat = dir / kCatalogName;
  if (!fs::exists(cat)) throw IoError("the model has no catalog", ErrorContext::inFile(cat));
  try {
    sql::Database db(cat, false);
    return integrityProblems(db);
  } catch (const IoError& e) {
    return {e.what()};
  }
}

ModelDatabase::ReadSnapshot ModelDatabase::readSnapshot() const {
  impl_->db.exec("BEGIN DEFERRED");
  // The snapshot starts at the first read: read now, so that it is of this moment.
  auto q = impl_->db.prepare("SELECT count(*) FROM meta");
  q.step();
  return ReadSnapshot(this);
}

ModelDatabase::ReadSnapshot::~ReadSnapshot() {
  if (!db_) return;
  try {
    db_->impl_->db.exec("COMMIT");
  } catch (const Error&) {
    // A read transaction has nothing to lose; the connection stays usable.
  }
}

std::set<std::string> ModelDatabase::sentencesWithSamples(const std::string& part) const {
  std::set<std::string> out;
  auto q = impl_->db.prepare("SELECT sentence FROM sample_blocks WHERE part = ?");
  q.bind(1, part);
  while (q.step()) out.insert(q.text(0));
  return out;
}

std::map<std::string, cv::Vec3f> ModelDatabase::baseLight() const {
  std::map<std::string, cv::Vec3f> out;
  auto q = impl_->db.prepare("SELECT value FROM meta WHERE key = 'base_light'");
  if (!q.step()) return out;
  const nlohmann::json j = nlohmann::json::parse(q.text(0), nullptr, false);
  if (j.is_discarded() || !j.is_object())
    throw DataError("the catalog's base_light is damaged (not a JSON object)", ErrorContext::inFile(impl_->db.path()));
  for (const auto& [sentence, v] : j.items()) {
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() || !v[2].is_number())
      throw DataError("the catalog's base_light of \"" + sentence + "\" is not three numbers",
                      ErrorContext::inFile(impl_->db.path()));
    out[sentence] = cv::Vec3f(v[0].get<float>(), v[1].get<float>(), v[2].get<float>());
  }
  return out;
}

Resampling ModelDatabase::sampleResampling() const {
  auto q = impl_->db.prepare("SELECT value FROM meta WHERE key = 'resampling'");
  if (!q.step()) return Resampling::Linear;
  const std::optional<Resampling> r = parseResampling(q.text(0));
  if (!r)
    throw DataError("the catalog names an unknown resampling \"" + q.text(0) + "\" (built by a newer version?)",
                    ErrorContext::inFile(impl_->db.path()));
  return *r;
}

std::filesystem::path ModelDatabase::sessionDir() const {
  auto q = impl_->db.prepare("SELECT value FROM meta WHERE key = 'session'");
  return q.step() ? std::filesystem::path(q.text(0)) : std::filesystem::path();
}

double ModelDatabase::samplePsnr(const std::string& part, int64_t frameId) const {
  const std::optional<PartIndex::Place> at = impl_->sampleAt(part, frameId);
  return at ? at->block->rows[at->row].psnr : 0;
}

EditResult ModelDatabase::discard(const std::string& sentence, FrameRange frames, const std::string& reason) {
  if (reason.empty()) throw DataError("say why the frames are discarded (a reason: laugh, head turned, ...)");
  return impl_->edit("discard",
                     {{"sentence", sentence}, {"first", frames.first}, {"last", frames.last}, {"reason", reason}});
}

EditResult ModelDatabase::restore(const std::string& sentence, FrameRange frames) {
  return impl_->edit("restore", {{"sentence", sentence}, {"first", frames.first}, {"last", frames.last}});
}

EditResult ModelDatabase::moveBoundary(const std::string& sentence, int index, Seconds time) {
  return impl_->edit("move-boundary", {{"sentence", sentence}, {"index", index}, {"time", time.count()}});
}

EditResult ModelDatabase::moveBoundaries(const std::vector<BoundaryMove>& moves, const std::string& description) {
  if (moves.empty()) throw DataError("no boundaries to move");
  nlohmann::json list = nlohmann::json::array();
  for (const auto& m : moves) list.push_back({{"sentence", m.sentence}, {"index", m.index}, {"time", m.time.count()}});
  Impl& m = *impl_;
  sql::Transaction t(m.db);
  const nlohmann::json params{{"moves", list}, {"description", description}};
  nlohmann::json undo;
  catalog::DerivedUpdate derived(m.db, editedSentences("move-boundaries", params), &m.centreRows);
  EditResult r = m.apply("move-boundaries", params, &undo);
  derived.apply();
  r.historyId = m.addHistory("move-boundaries", r.description, params, undo);
  t.commit();
  m.centreRows.committed();
  return r;
}

std::optional<EditResult> ModelDatabase::undo() {
  Impl& m = *impl_;
  sql::Transaction t(m.db);
  sql::Statement q = m.stepEntry(true);
  if (!q.hasRow()) return std::nullopt;
  EditResult r;
  r.historyId = q.integer(0);
  const std::string op = q.text(1);
  r.description = "undo: " + q.text(2);
  std::optional<catalog::DerivedUpdate> derived;
  try {
    const nlohmann::json params = nlohmann::json::parse(q.text(3));
    if (op != "set-mask")  // a mask changes no label or frame
      derived.emplace(m.db, editedSentences(op, params), &m.centreRows);
    m.undoEntry(op, params, nlohmann::json::parse(q.text(4)), r);
  } catch (const nlohmann::json::exception& e) {
    throw DataError(
        "history entry " + std::to_string(r.historyId) + " is damaged (" + e.what() + "): it cannot be undone",
        ErrorContext::inFile(m.db.path()));
  }
  if (derived) derived->apply();
  auto u = m.db.prepare("UPDATE history SET undone = 1 WHERE id = ?");
  u.bind(1, r.historyId).run();
  t.commit();
  if (derived) m.centreRows.committed();
  return r;
}

void ModelDatabase::Impl::undoEntry(const std::string& op, const nlohmann::json& params, const nlohmann::json& undo,
                                    EditResult& r) {
  Impl& m = *this;
  if (op == "discard" || op == "restore") {
    m.restoreStates(undo);
    r.framesChanged = static_cast<int64_t>(undo.size());
  } else if (op == "move-boundary") {
    m.setBoundary(params.at("sentence"), jsonWhole<int>(params.at("index")), undo.at("time").get<double>());
    r.framesChanged = 1;
  } else if (op == "move-boundaries") {
    for (auto it = undo.rbegin(); it != undo.rend(); ++it)
      m.setBoundary(it->at("sentence"), jsonWhole<int>(it->at("index")), it->at("time").get<double>());
    r.framesChanged = static_cast<int64_t>(undo.size());
  } else if (op == "set-mask") {
    if (undo.is_null()) {
      auto d = m.db.prepare("DELETE FROM masks WHERE part = ?");
      d.bind(1, params.at("part").get<std::string>()).run();
    } else {
      m.writeMaskRow(undo);
    }
  } else {
    // As apply() refuses it: the entry stays as it is (the transaction rolls back).
    throw DataError("unknown edit \"" + op + "\" in the history (entry " + std::to_string(r.historyId) +
                    "): it cannot be undone");
  }
}

std::optional<EditResult> ModelDatabase::redo() {
  Impl& m = *impl_;
  sql::Transaction t(m.db);
  sql::Statement q = m.stepEntry(false);
  if (!q.hasRow()) return std::nullopt;
  const int64_t id = q.integer(0);
  const std::string op = q.text(1);
  nlohmann::json undo;
  EditResult r;
  std::optional<catalog::DerivedUpdate> derived;
  try {
    const nlohmann::json params = nlohmann::json::parse(q.text(3));
    if (op != "set-mask") derived.emplace(m.db, editedSentences(op, params), &m.centreRows);
    r = m.apply(op, params, &undo);
  } catch (const nlohmann::json::exception& e) {
    throw DataError("history entry " + std::to_string(id) + " is damaged (" + e.what() + "): it cannot be redone",
                    ErrorContext::inFile(m.db.path()));
  }
  r.historyId = id;
  r.description = "redo: " + r.description;
  if (derived) derived->apply();
  auto u = m.db.prepare("UPDATE history SET undone = 0, undo = ? WHERE id = ?");
  u.bind(1, undo.dump()).bind(2, id).run();
  t.commit();
  if (derived) m.centreRows.committed();
  if (std::find(m.own.begin(), m.own.end(), id) == m.own.end()) m.own.push_back(id);
  return r;
}

std::vector<HistoryEntry> ModelDatabase::history() const {
  std::vector<HistoryEntry> out;
  auto q = impl_->db.prepare("SELECT id, time, operation, description, undone FROM history ORDER BY id");
  while (q.step()) out.push_back({q.integer(0), q.text(1), q.text(2), q.text(3), q.integer(4) != 0});
  return out;
}

ModelStatistics ModelDatabase::statistics() const {
  ModelStatistics s;
  auto& db = impl_->db;
  {
    auto q = db.prepare("SELECT COUNT(*) FROM sentences WHERE used > 0");
    q.step();
    s.sentences = static_cast<int>(q.integer(0));
  }
  {
    auto q = db.prepare("SELECT COALESCE(SUM(frames), 0), (SELECT COUNT(*) FROM discards) FROM frame_blocks");
    q.step();
    s.frames = q.integer(0);
    s.discarded = q.integer(1);
  }
  s.visemeLevel = catalog::visemeLevel(db);
  {
    const VisemeHierarchy& vh = VisemeHierarchy::builtin();
    const int level = std::clamp(s.visemeLevel, 0, vh.levelCount() - 1);
    std::array<int64_t, kPhonemeCount> kept{};
    const std::map<int64_t, std::string> discards = catalog::readDiscards(db, 0, catalog::kMaxId);
    catalog::forEachFrameBlock(
        db, false, [&](const std::string&, const catalog::FramePlace&, std::vector<catalog::FrameRow>& rows) {
          for (const auto& r : rows)
            if (!discards.count(r.id)) ++kept[index(r.phoneme)];
        });
    for (int p = 0; p < kPhonemeCount; ++p)
      if (kept[p]) s.lookupSizes[std::string(vh.className(level, static_cast<Phoneme>(p)))] += kept[p];
  }
  s.parts = impl_->parts;
  for (const auto& p : s.parts) s.totalBytes += p.archiveBytes;
  std::error_code ec;
  const auto catalogBytes = fs::file_size(impl_->dir / kCatalogName, ec);
  if (ec)
    throw IoError("can't read the catalog's size: " + ec.message(), ErrorContext::inFile(impl_->dir / kCatalogName));
  s.totalBytes += static_cast<int64_t>(catalogBytes);
  return s;
}

std::string ModelStatistics::text() const {
  std::string out;
  char b[320];
  std::snprintf(b, sizeof b, "%d sentences, %lld frames (%lld discarded), %.1f MB in all\n", sentences,
                static_cast<long long>(frames), static_cast<long long>(discarded), totalBytes / 1e6);
  out += b;
  for (const auto& p : parts) {
    const double px = static_cast<double>(p.view.width) * p.view.height;
    std::snprintf(
        b, sizeof b,
        "  %-12s %s %dx%d%s, %s %s, %lld samples, %.0f bytes each (%.3f bits/pixel), PSNR mean %.1f dB (min %.1f)",
        p.name.c_str(), p.normalized ? "normalized" : "recorded  ", p.view.width, p.view.height,
        p.normalized ? (" at " + std::to_string(p.view.pxPerMm).substr(0, 4) + " px/mm").c_str() : "",
        std::string(sampleCodecName(p.codec)).c_str(), p.chroma444 ? "4:4:4" : "4:2:0",
        static_cast<long long>(p.samples), p.samples ? static_cast<double>(p.archiveBytes) / p.samples : 0.0,
        p.samples ? 8.0 * p.archiveBytes / p.samples / px : 0.0, p.meanPsnr, p.minPsnr);
    out += b;
    if (p.pcaComponents) {
      std::snprintf(b, sizeof b, ", %d PCA components keep %.1f%% of the variance", p.pcaComponents,
                    100 * p.pcaVariance);
      out += b;
    }
    out += "\n";
  }
  std::snprintf(b, sizeof b, "  viseme lookup (level %d):", visemeLevel);
  out += b;
  for (const auto& [v, n] : lookupSizes) out += " " + v + " " + std::to_string(n);
  out += "\n";
  return out;
}

}  // namespace thead::core
