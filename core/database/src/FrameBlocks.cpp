#include "FrameBlocks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "BlockCoding.h"
#include "RangeCoder.h"
#include "thead/base/Error.h"
#include "thead/database/VisualStats.h"

namespace thead::core::catalog {

namespace {

constexpr uint8_t kFramesFormat = 2;
constexpr uint8_t kNoPosition = 255;  // a segment position that is not a number
constexpr int kPositionLevels = 254;
constexpr int64_t kMaxCode = int64_t(1) << 50;  // a value or time code (quanta or us) in absolute value
constexpr int64_t kMaxFrame = int64_t(1) << 40;
constexpr int64_t kMaxBlockFrames = int64_t(1) << 20;  // a sentence's: 11.6 hours at 25 fps
constexpr double kMicro = 1e6;

bool inRange(int64_t v, int64_t bound) { return v >= -bound && v <= bound; }

/// A value as a whole number of its quantum, if it is a number that fits.
std::optional<int64_t> codeOf(double v, double quantum) {
  if (!std::isfinite(v)) return std::nullopt;
  const double q = std::round(v / quantum);
  if (!(std::abs(q) <= static_cast<double>(kMaxCode))) return std::nullopt;
  return static_cast<int64_t>(q);
}

uint8_t positionCode(double p) {
  if (!std::isfinite(p)) return kNoPosition;
  return static_cast<uint8_t>(std::lround(std::clamp(p, 0.0, 1.0) * kPositionLevels));
}

/// The adaptive models of a block's numbers: each frame's flags (at a centre; labels change; no
/// time; steps other than 1; time off its step), its steps, labels, position and time, and per
/// value column whether the frame has one and its change.
struct FrameModels {
  uint16_t centre = kProbHalf, change = kProbHalf, noTime = kProbHalf, steps = kProbHalf, timeOff = kProbHalf;
  IntModel idStep, frameStep, phoneme[3], position, time;
  std::array<uint16_t, kFrameValueCount> has;
  std::array<IntModel, kFrameValueCount> value;
  FrameModels() { has.fill(kProbHalf); }
};

}  // namespace

std::string encodeFrames(const std::vector<FrameRow>& rows, FramePlace* place) {
  if (rows.empty() || rows.size() > static_cast<size_t>(kMaxBlockFrames))
    throw std::logic_error("encodeFrames: no rows, or more than a block holds");
  for (size_t i = 1; i < rows.size(); ++i)
    if (rows[i].id <= rows[i - 1].id || rows[i].frame < rows[i - 1].frame)
      throw std::logic_error("encodeFrames: frames out of order");
  if (rows.front().id < 0 || rows.back().id > kMaxId || !inRange(rows.front().frame, kMaxFrame) ||
      !inRange(rows.back().frame, kMaxFrame))
    throw std::logic_error("encodeFrames: ids or frame numbers out of range");
  *place = {rows.front().id, rows.back().id, static_cast<int64_t>(rows.size())};
  BlockWriter w;
  w.byte(kFramesFormat);
  w.varint(rows.size());
  w.signedVarint(rows.front().frame);
  // Two coded runs, the labels' first (its length before it) so that a reader of the labels
  // alone stops there. Labels: each frame's flags, its steps when they are not 1, the phonemes
  // where they change, the segment position's change, the time's change of step where it has
  // one. Values: each frame's, column by column within the frame.
  RangeEncoder e, ev;
  FrameModels m;
  int64_t t = 0, step = 0, position = 0;
  std::array<int64_t, kFrameValueCount> last{};
  const FrameRow* prev = nullptr;
  for (const FrameRow& r : rows) {
    const std::optional<int64_t> code = codeOf(r.time, 1 / kMicro);
    const bool change = !prev || r.phoneme != prev->phoneme || r.previous != prev->previous || r.next != prev->next;
    const int64_t idStep = prev ? r.id - prev->id : 1, frameStep = prev ? r.frame - prev->frame : 1;
    const bool steps = idStep != 1 || frameStep != 1;
    const int64_t off = code ? *code - (t + step) : 0;
    e.bit(m.centre, r.atCentre), e.bit(m.change, change), e.bit(m.noTime, !code), e.bit(m.steps, steps);
    if (steps)
      e.uint(m.idStep, static_cast<uint64_t>(idStep - 1)), e.uint(m.frameStep, static_cast<uint64_t>(frameStep));
    if (change) {
      const Phoneme ps[] = {r.phoneme, r.previous, r.next};
      for (int k = 0; k < 3; ++k) e.uint(m.phoneme[k], static_cast<uint64_t>(index(ps[k])));
    }
    const int64_t pos = positionCode(r.segmentPosition);
    e.sint(m.position, pos - position), position = pos;
    if (code) {
      e.bit(m.timeOff, off != 0);
      if (off != 0) e.sint(m.time, off);
      step = *code - t, t = *code;
    }
    for (int c = 0; c < kFrameValueCount; ++c) {
      const std::optional<int64_t> v = codeOf(r.values[c], kFrameQuantum[c]);
      ev.bit(m.has[c], v.has_value());
      if (v) ev.sint(m.value[c], *v - last[c]), last[c] = *v;
    }
    prev = &r;
  }
  const std::string labels = e.finish();
  w.varint(labels.size());
  w.out += labels;
  w.out += ev.finish();
  return std::move(w.out);
}

std::vector<FrameRow> decodeFrames(const void* data, size_t size, const FramePlace& place, bool withValues,
                                   const std::filesystem::path& catalog, const std::string& what,
                                   int64_t valuesThrough) {
  const auto* b = static_cast<const uint8_t*>(data);
  BlockReader r{b, b + size, catalog, what};
  if (!data || r.byte() != kFramesFormat) r.damaged("not a frame block");
  const uint64_t n = r.varint();
  if (n == 0 || n != static_cast<uint64_t>(place.count)) r.damaged("its frame count disagrees with its row");
  if (n > static_cast<uint64_t>(kMaxBlockFrames)) r.damaged("more frames than a sentence holds");
  if (place.firstId < 0 || place.lastId < place.firstId || place.lastId > kMaxId)
    r.damaged("its frame ids are out of range");
  if (n - 1 > static_cast<uint64_t>(place.lastId - place.firstId)) r.damaged("more frames than its ids hold");
  const int64_t firstFrame = r.signedVarint();
  if (!inRange(firstFrame, kMaxFrame)) r.damaged("a frame number out of range");
  // (grown as frames decode: a damaged count costs no memory beyond what its bytes decode to)
  std::vector<FrameRow> rows;
  rows.reserve(std::min<uint64_t>(n, 4096));
  const uint64_t labelBytes = r.varint();
  if (labelBytes > static_cast<uint64_t>(r.end - r.p)) r.damaged("its labels run past its end");
  BlockReader lr{r.p, r.p + labelBytes, catalog, what}, vr{r.p + labelBytes, r.end, catalog, what};
  RangeDecoder d(lr);
  FrameModels m;
  int64_t t = 0, step = 0, position = 0;
  std::array<int64_t, kFrameValueCount> last{};
  for (uint64_t i = 0; i < n; ++i) {
    rows.emplace_back();
    FrameRow& f = rows.back();
    f.atCentre = d.bit(m.centre);
    const bool change = d.bit(m.change), noTime = d.bit(m.noTime), steps = d.bit(m.steps);
    if (i == 0 && (!change || steps)) r.damaged("its first frame's flags");
    uint64_t idStep = 1, frameStep = 1;
    if (steps) idStep = d.uint(m.idStep) + 1, frameStep = d.uint(m.frameStep);
    if (i == 0) {
      f.id = place.firstId, f.frame = firstFrame;
    } else {
      if (idStep > static_cast<uint64_t>(place.lastId - rows[i - 1].id)) r.damaged("frame ids out of order");
      if (frameStep > static_cast<uint64_t>(kMaxFrame - rows[i - 1].frame)) r.damaged("a frame number out of range");
      f.id = rows[i - 1].id + static_cast<int64_t>(idStep);
      f.frame = rows[i - 1].frame + static_cast<int64_t>(frameStep);
    }
    if (change) {
      Phoneme* ps[] = {&f.phoneme, &f.previous, &f.next};
      for (int k = 0; k < 3; ++k) {
        const uint64_t p = d.uint(m.phoneme[k]);
        if (p >= static_cast<uint64_t>(kPhonemeCount)) r.damaged("a phoneme number");
        *ps[k] = static_cast<Phoneme>(p);
      }
    } else {
      f.phoneme = rows[i - 1].phoneme, f.previous = rows[i - 1].previous, f.next = rows[i - 1].next;
    }
    const int64_t dp = d.sint(m.position);
    if (!inRange(dp, 255) || position + dp < 0 || position + dp > 255) r.damaged("a segment position");
    position += dp;
    if (position > kPositionLevels && position != kNoPosition) r.damaged("a segment position");
    f.segmentPosition = position == kNoPosition ? NAN : static_cast<double>(position) / kPositionLevels;
    if (noTime) {
      f.time = NAN;
    } else {
      const int64_t off = d.bit(m.timeOff) ? d.sint(m.time) : 0;
      if (!inRange(off, 4 * kMaxCode)) r.damaged("a time out of range");
      const int64_t code = t + step + off;  // (each within 2^50: no overflow)
      if (!inRange(code, kMaxCode)) r.damaged("a time out of range");
      step = code - t, t = code;
      f.time = static_cast<double>(code) / kMicro;
    }
    f.values.fill(NAN);
  }
  if (rows.back().id != place.lastId) r.damaged("its last frame disagrees with its row");
  d.finish();
  if (!withValues) return rows;
  RangeDecoder dv(vr);
  for (FrameRow& f : rows) {
    if (f.id > valuesThrough) return rows;  // (the rest not read)
    for (int c = 0; c < kFrameValueCount; ++c) {
      if (!dv.bit(m.has[c])) continue;
      const int64_t change = dv.sint(m.value[c]);
      if (!inRange(change, 2 * kMaxCode)) r.damaged("a value out of range");
      last[c] += change;
      if (!inRange(last[c], kMaxCode)) r.damaged("a value out of range");
      f.values[c] = static_cast<double>(last[c]) * kFrameQuantum[c];
    }
  }
  dv.finish();
  return rows;
}

std::map<int64_t, std::string> readDiscards(sql::Database& db, int64_t firstId, int64_t lastId) {
  std::map<int64_t, std::string> out;
  auto q = db.prepare("SELECT id, reason FROM discards WHERE id BETWEEN ? AND ?");
  q.bind(1, firstId).bind(2, lastId);
  while (q.step()) out.emplace(q.integer(0), q.text(1));
  return out;
}

namespace {

/// Removes the centre_frames rows of a sentence's frames at segment centres.
void removeCentres(sql::Database& db, const std::vector<FrameRow>& rows) {
  auto d = db.prepare("DELETE FROM centre_frames WHERE phoneme = ? AND hash = ? AND id = ?");
  for (const FrameRow& f : rows)
    if (f.atCentre)
      d.bind(1, phonemeName(f.phoneme)).bind(2, static_cast<int64_t>(centreHash(f.id))).bind(3, f.id).run();
}

void insertCentres(sql::Database& db, const std::vector<FrameRow>& rows) {
  if (rows.empty()) return;
  const std::map<int64_t, std::string> discards = readDiscards(db, rows.front().id, rows.back().id);
  auto ins = db.prepare("INSERT OR REPLACE INTO centre_frames(phoneme, hash, id) VALUES (?, ?, ?)");
  for (const FrameRow& f : rows)
    if (f.atCentre && !discards.count(f.id))
      ins.bind(1, phonemeName(f.phoneme)).bind(2, static_cast<int64_t>(centreHash(f.id))).bind(3, f.id).run();
}

}  // namespace

void refreshCentreFrames(sql::Database& db, const std::vector<FrameRow>& rows) {
  removeCentres(db, rows);
  insertCentres(db, rows);
}

void writeFrameBlock(sql::Database& db, const std::string& sentence, const std::vector<FrameRow>& rows) {
  {
    // The block it replaces: its centre frames go with it.
    FrameBlockReader old(db);
    removeCentres(db, old.sentence(sentence, false));
  }
  if (rows.empty()) {
    auto d = db.prepare("DELETE FROM frame_blocks WHERE sentence = ?");
    d.bind(1, sentence).run();
    return;
  }
  FramePlace place;
  const std::string blob = encodeFrames(rows, &place);
  auto q = db.prepare(
      "INSERT OR REPLACE INTO frame_blocks(sentence, first_id, last_id, frames, data) VALUES (?, ?, ?, ?, ?)");
  q.bind(1, sentence).bind(2, place.firstId).bind(3, place.lastId).bind(4, place.count);
  q.bindBlob(5, blob.data(), blob.size()).run();
  insertCentres(db, rows);
}

namespace {

constexpr const char* kFrameBlockColumns = "SELECT sentence, first_id, last_id, frames, data FROM frame_blocks ";

}  // namespace

FrameBlockReader::FrameBlockReader(sql::Database& db)
    : db_(db),
      bySentence_(db.prepare(std::string(kFrameBlockColumns) + "WHERE sentence = ?")),
      byId_(db.prepare(std::string(kFrameBlockColumns) + "WHERE first_id <= ? ORDER BY first_id DESC LIMIT 1")) {}

const std::vector<FrameRow>& FrameBlockReader::decodeRow(sql::Statement& q, bool withValues, int64_t valuesThrough) {
  sentence_ = q.text(0);
  place_ = {q.integer(1), q.integer(2), q.integer(3)};
  withValues_ = withValues;
  valuesThrough_ = valuesThrough;
  int bytes = 0;
  const void* data = q.blob(4, &bytes);
  try {
    rows_ = decodeFrames(data, static_cast<size_t>(bytes), place_, withValues, db_.path(),
                         "frame block of sentence " + sentence_, valuesThrough);
  } catch (...) {
    place_ = {0, -1, 0}, rows_.clear(), sentence_.clear();
    throw;
  }
  return rows_;
}

const std::vector<FrameRow>& FrameBlockReader::sentence(const std::string& id, bool withValues) {
  if (id == sentence_ && place_.lastId >= place_.firstId &&
      (!withValues || (withValues_ && valuesThrough_ >= place_.lastId)))
    return rows_;
  bySentence_.bind(1, id);
  if (!bySentence_.step()) {
    bySentence_.reset();
    place_ = {0, -1, 0}, rows_.clear(), sentence_.clear();
    return rows_;
  }
  try {
    decodeRow(bySentence_, withValues);
  } catch (...) {
    bySentence_.reset();
    throw;
  }
  bySentence_.reset();
  return rows_;
}

std::optional<FrameRow> FrameBlockReader::find(int64_t frameId, std::string* sentence,
                                               const std::vector<int64_t>* next) {
  if (!(place_.firstId <= frameId && frameId <= place_.lastId && withValues_ && frameId <= valuesThrough_)) {
    byId_.bind(1, frameId);
    if (!byId_.step() || byId_.integer(2) < frameId) {
      byId_.reset();
      return std::nullopt;
    }
    int64_t through = INT64_MAX;
    if (next) {  // the last id asked for next that this block holds
      const int64_t last = byId_.integer(2);
      auto it = std::upper_bound(next->begin(), next->end(), last);
      through = std::max(frameId, it == next->begin() ? frameId : *(it - 1));
    }
    try {
      decodeRow(byId_, true, through);
    } catch (...) {
      byId_.reset();
      throw;
    }
    byId_.reset();
  }
  auto it =
      std::lower_bound(rows_.begin(), rows_.end(), frameId, [](const FrameRow& f, int64_t id) { return f.id < id; });
  if (it == rows_.end() || it->id != frameId) return std::nullopt;
  if (sentence) *sentence = sentence_;
  return *it;
}

void forEachFrameBlock(
    sql::Database& db, bool withValues,
    const std::function<void(const std::string&, const FramePlace&, std::vector<FrameRow>&)>& visit) {
  auto q = db.prepare(
      "SELECT b.sentence, b.first_id, b.last_id, b.frames, b.data FROM frame_blocks b JOIN sentences s ON s.id = "
      "b.sentence ORDER BY s.ord");
  while (q.step()) {
    const std::string sentence = q.text(0);
    const FramePlace place{q.integer(1), q.integer(2), q.integer(3)};
    int bytes = 0;
    const void* data = q.blob(4, &bytes);
    std::vector<FrameRow> rows = decodeFrames(data, static_cast<size_t>(bytes), place, withValues, db.path(),
                                              "frame block of sentence " + sentence);
    visit(sentence, place, rows);
  }
}

}  // namespace thead::core::catalog
