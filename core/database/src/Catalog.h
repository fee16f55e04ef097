#pragma once
// Internal: the catalog schema, frame labelling from phoneme segments, and the recomputation of
// what depends on labels and discards -- shared by the builder and the scrubbing edits.

#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "Sqlite.h"
#include "thead/base/Time.h"
#include "thead/database/VisualStats.h"
#include "thead/phonetics/Phoneme.h"

namespace thead::core::catalog {

inline constexpr const char* kSchema = R"SQL(
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE sentences(id TEXT PRIMARY KEY, ord INTEGER NOT NULL, transcript TEXT, frames INTEGER, fps REAL, used INTEGER);
CREATE TABLE segments(sentence TEXT NOT NULL REFERENCES sentences(id), idx INTEGER NOT NULL, phoneme TEXT NOT NULL,
                      begin_us INTEGER NOT NULL, end_us INTEGER NOT NULL, PRIMARY KEY(sentence, idx)) WITHOUT ROWID;
CREATE TABLE parts(name TEXT PRIMARY KEY, normalized INTEGER, width INTEGER, height INTEGER, px_per_mm REAL,
                   origin_x REAL, origin_y REAL, offset_x REAL, offset_y REAL, codec TEXT, chroma444 INTEGER, archive TEXT,
                   samples INTEGER, bytes INTEGER, pca_components INTEGER, pca_variance REAL, mean_psnr REAL,
                   min_psnr REAL);
CREATE TABLE sample_blocks(part TEXT NOT NULL, sentence TEXT NOT NULL REFERENCES sentences(id),
                           first_frame INTEGER NOT NULL, last_frame INTEGER NOT NULL, first_ordinal INTEGER NOT NULL,
                           first_offset INTEGER NOT NULL, samples INTEGER NOT NULL, data BLOB NOT NULL,
                           PRIMARY KEY(part, sentence));
CREATE INDEX sample_blocks_by_frame ON sample_blocks(part, first_frame);
CREATE TABLE masks(part TEXT PRIMARY KEY, inner_contour TEXT NOT NULL, outer_contour TEXT NOT NULL, png TEXT NOT NULL);
CREATE TABLE pca(part TEXT PRIMARY KEY, grid_w INTEGER, grid_h INTEGER, mean BLOB, components BLOB,
                 eigenvalues BLOB, total_variance REAL);
CREATE TABLE expressions(part TEXT NOT NULL, name TEXT NOT NULL, sentence TEXT NOT NULL REFERENCES sentences(id),
                         duration_s REAL, PRIMARY KEY(part, name, sentence));
CREATE TABLE feature_weights(idx INTEGER PRIMARY KEY, name TEXT, overlap REAL, weight REAL, mean REAL, stddev REAL);
CREATE TABLE viseme_distance(a TEXT, b TEXT, distance REAL, PRIMARY KEY(a, b));
CREATE TABLE acoustic_blocks(sentence TEXT PRIMARY KEY REFERENCES sentences(id), first_frame INTEGER NOT NULL,
                             data BLOB NOT NULL);
CREATE TABLE history(id INTEGER PRIMARY KEY, time TEXT NOT NULL, operation TEXT NOT NULL, description TEXT,
                     params TEXT NOT NULL, undo TEXT NOT NULL, undone INTEGER NOT NULL DEFAULT 0);
)SQL";  // (and the frame tables: FrameBlocks.h, kFrameTables)

/// A segment time as the catalog keeps it: whole microseconds.
inline int64_t segmentMicros(double seconds) { return static_cast<int64_t>(std::llround(seconds * 1e6)); }
inline double segmentSeconds(int64_t micros) { return static_cast<double>(micros) / 1e6; }

struct Segment {
  Phoneme phoneme = Phoneme::Sil;
  TimeRange range;
};

struct FrameLabel {
  Phoneme phoneme = Phoneme::Sil, previous = Phoneme::Sil, next = Phoneme::Sil;
  double position = 0;
  bool atCentre = false;
};

/// Labels frames at the given times (seconds) from a sentence's segments (sorted, may have gaps:
/// silence). The frame nearest a segment's centre, inside it, is marked atCentre.
std::vector<FrameLabel> labelFrames(const std::vector<Segment>& segments, const std::vector<double>& times);

/// Writes the frames' labels of one sentence from its segments table.
void relabelSentence(sql::Database& db, const std::string& sentence);

/// The visual features (mouth width, upper and lower lip, opening, the part's PCA coefficients) of every
/// kept frame with its labels.
LabelledFeatures loadFeatures(sql::Database& db, const std::string& part);
/// The same of the kept frames of some sentences only.
LabelledFeatures loadFeatures(sql::Database& db, const std::string& part, const std::vector<std::string>& sentences);

/// The viseme level of the lookup table (meta "viseme_level"; 3 if unset).
int visemeLevel(sql::Database& db);

/// Recomputes feature weights and the viseme distance matrix from the kept frames, and the
/// statistics they come from
/// (feature_statistics, centre_medians) that let an edit update them (DerivedUpdate).
void recomputeDerived(sql::Database& db);

/// The feature rows of the centre frames that the centre medians take, kept by one connection
/// between its edits, so that an edit reads from the blocks only the chosen frames it has not
/// read before (issue 30). Right while no other connection has committed since (the
/// connection's data_version) and the last edit that used it committed; otherwise emptied.
struct CentreRowCache {
  /// Per phoneme whose chosen rows are all here: frame id -> feature row (empty: the frame has
  /// no mouth sample and takes no part).
  std::map<int, std::map<int64_t, std::vector<float>>> rows;
  /// The connection's data_version when the rows were last right; unset while an edit is in
  /// flight, or before the first.
  std::optional<int64_t> dataVersion;
  /// The data_version an edit in flight read inside its write transaction (which no other
  /// connection can commit beside): what the rows are right for once it commits.
  int64_t editVersion = -1;
  /// Called after a commit of the transaction in which a DerivedUpdate used the cache.
  void committed() { dataVersion = editVersion; }
};

/// What an edit of some sentences changes in the derived tables, applied without reading the rest
/// of the model: made before the edit (it reads the sentences' kept frames), apply() after it
/// (reads them again; takes the old rows out of the statistics and puts the new ones in;
/// recomputes the centre medians of the phonemes whose centre frames changed, then the
/// weights and distances from the statistics). The histogram ranges stay those of the last full
/// recompute. A catalog without the statistics (built before them, or edited by a version that
/// rewrites the weights: a trigger then drops them) is recomputed in full. With a cache, the
/// chosen centre rows it holds are not read again (the caller calls cache->committed after
/// the commit).
class DerivedUpdate {
 public:
  DerivedUpdate(sql::Database& db, std::vector<std::string> sentences, CentreRowCache* cache = nullptr);
  void apply();

 private:
  /// The full recompute, the cache emptied.
  void recomputeAll();
  /// The rows each phoneme's medians take now, from the cache, the edited sentences' rows
  /// (`after`) and, for the rest, the blocks; the cache then holds exactly them.
  std::map<int, LabelledFeatures> chosenRows(const std::vector<int>& phonemes, const LabelledFeatures& after);

  sql::Database& db_;
  std::vector<std::string> sentences_;
  LabelledFeatures before_;
  CentreRowCache* cache_ = nullptr;
};

}  // namespace thead::core::catalog
