#pragma once
// Internal: a sentence's frames as one row of frame_blocks (catalog version 3) instead of a row
// per frame. The blob keeps each frame's flags, its id and frame-number steps (where they are not
// 1), its labels (the phonemes as numbers, written where they change; the segment position to
// 1/254), its time to 1 us (as the change of its step, where it changes), and its numbers --
// head pose, lip and lid geometry, confidence -- as whole multiples of kFrameQuantum, each column
// a run of differences from the frame before.
// Discards are rows of their own table (discards); the kept frames at segment centres, which
// the centre medians sample, are rows of centre_frames.

#include <array>
#include <climits>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "Sqlite.h"
#include "thead/phonetics/Phoneme.h"

namespace thead::core::catalog {

/// The numbers a frame keeps, their places in FrameRow::values.
enum FrameValue : int {
  kRx,
  kRy,
  kRz,  ///< head rotation, degrees
  kTx,
  kTy,
  kTz,  ///< head translation, mm
  kMouthWidth,
  kUpperLip,
  kLowerLip,
  kOpening,
  kEyeHeight,   ///< geometric features, head-frame mm
  kConfidence,  ///< the analysis' confidence, 0..1
  kFrameValueCount
};

/// What a value is kept to: 0.01 degree or mm (a hundredth of a pixel of GRID's faces, a tenth of
/// the analysis' own scatter), 0.01 of confidence.
inline constexpr std::array<double, kFrameValueCount> kFrameQuantum = {1e-2, 1e-2, 1e-2, 1e-2, 1e-2, 1e-2,
                                                                       1e-2, 1e-2, 1e-2, 1e-2, 1e-2, 1e-2};

/// One frame as its sentence's block keeps it.
struct FrameRow {
  int64_t id = 0;
  int64_t frame = 0;                              ///< in its recording
  double time = 0;                                ///< seconds, kept to 1 us; NaN when unknown
  std::array<double, kFrameValueCount> values{};  ///< NaN when not measured
  Phoneme phoneme = Phoneme::Sil, previous = Phoneme::Sil, next = Phoneme::Sil;
  double segmentPosition = 0;  ///< 0..1 in its segment, kept to 1/254
  bool atCentre = false;       ///< the frame nearest its segment's centre
};

/// A block's row beside its blob.
struct FramePlace {
  int64_t firstId = 0, lastId = 0, count = 0;
};

/// The tables of version 3 that hold the frames.
inline constexpr const char* kFrameTables = R"SQL(
CREATE TABLE frame_blocks(sentence TEXT PRIMARY KEY REFERENCES sentences(id), first_id INTEGER NOT NULL,
                          last_id INTEGER NOT NULL, frames INTEGER NOT NULL, data BLOB NOT NULL);
CREATE INDEX frame_blocks_by_id ON frame_blocks(first_id);
CREATE TABLE discards(id INTEGER PRIMARY KEY, reason TEXT NOT NULL DEFAULT '');
CREATE TABLE centre_frames(phoneme TEXT NOT NULL, hash INTEGER NOT NULL, id INTEGER NOT NULL,
                           PRIMARY KEY(phoneme, hash, id)) WITHOUT ROWID;
)SQL";

/// Encodes a sentence's frames (ids ascending, frame numbers not descending). Throws
/// std::logic_error for rows that are not so.
std::string encodeFrames(const std::vector<FrameRow>& rows, FramePlace* place);

/// Decodes a block, its numbers only when withValues (else they are left NaN), and then only
/// those of the frames up to id valuesThrough (the rest of the numbers' run is not read). Throws
/// DataError naming the catalog and the block for a blob that is damaged or disagrees with its row.
std::vector<FrameRow> decodeFrames(const void* data, size_t size, const FramePlace& place, bool withValues,
                                   const std::filesystem::path& catalog, const std::string& what,
                                   int64_t valuesThrough = INT64_MAX);

/// Writes (replacing) a sentence's block and its kept centre frames; an empty rows removes them.
void writeFrameBlock(sql::Database& db, const std::string& sentence, const std::vector<FrameRow>& rows);

/// centre_frames of one sentence's frames made again from its rows and the discards (after a
/// discard or restore: its labels, which say which rows are there, as they were).
void refreshCentreFrames(sql::Database& db, const std::vector<FrameRow>& rows);

/// The discarded frames with ids in [firstId, lastId]: id -> reason.
std::map<int64_t, std::string> readDiscards(sql::Database& db, int64_t firstId, int64_t lastId);

/// Blocks read by sentence or by frame id through prepared statements, the last block decoded
/// kept until another is asked for.
class FrameBlockReader {
 public:
  explicit FrameBlockReader(sql::Database& db);
  /// A sentence's frames (empty when it has none).
  const std::vector<FrameRow>& sentence(const std::string& id, bool withValues = true);
  /// The frame of an id, if the model has it; its sentence into *sentence when given. With the
  /// ids that will be asked for next (sorted), a block's numbers are decoded only as far as the
  /// last of them it holds.
  std::optional<FrameRow> find(int64_t frameId, std::string* sentence = nullptr,
                               const std::vector<int64_t>* next = nullptr);

 private:
  const std::vector<FrameRow>& decodeRow(sql::Statement& q, bool withValues, int64_t valuesThrough = INT64_MAX);
  sql::Database& db_;
  sql::Statement bySentence_, byId_;
  std::string sentence_;
  FramePlace place_{0, -1, 0};
  bool withValues_ = false;
  int64_t valuesThrough_ = INT64_MAX;  // (the last id of rows_ with its numbers)
  std::vector<FrameRow> rows_;
};

/// Calls visit(sentence, rows) with each block in the sentences' order (sentences.ord), one
/// decoded block in memory at a time; the numbers only when withValues.
void forEachFrameBlock(sql::Database& db, bool withValues,
                       const std::function<void(const std::string&, const FramePlace&, std::vector<FrameRow>&)>& visit);

}  // namespace thead::core::catalog
