#pragma once
// Unit selection for the mouth (thesis §3.3.3-3.3.8): for every output frame, the database sample
// that keeps the lips in sync (target cost, Eq. 3-1, 3-2, over the phonetic context with the
// talent's viseme distance matrix) and the animation smooth (concatenation cost, Eq. 3-4..3-6),
// by a Viterbi search over a graph pruned to the beam of Eq. 3-3, weighted as in Eq. 3-7.
// One departure: the arc from a sample to its recorded successor costs nothing (g = 0 and no
// visual distance), since consecutively recorded frames are smooth whatever the features say;
// with the visual distance on it, repeating a frame (w1 only) was cheaper than playing on.

#include <cstdint>
#include <string>
#include <vector>

#include "thead/database/VisualStats.h"
#include "thead/labels/LabelTimeline.h"
#include "thead/phonetics/Phoneme.h"

namespace thead::core {

class ModelDatabase;

/// What the search needs of a model, in flat arrays (one entry per kept mouth sample, in
/// recording order).
struct SelectionDatabase {
  std::vector<int64_t> frameId;   ///< the model's frame id
  std::vector<int32_t> sequence;  ///< recorded sequence (sentence) number
  std::vector<int32_t> frame;     ///< frame number in its sequence
  std::vector<uint8_t> phoneme;   ///< Phoneme index
  std::vector<float> opening;     ///< inner lip opening, mm (NaN if not measured): for evaluation
  std::vector<std::string> sequenceNames;  ///< sentence id of each sequence number
  int featureCount = 0;
  std::vector<float> features;    ///< featureCount per entry: standardized, weighted visual features
  VisemeDistanceMatrix distances; ///< M of Eq. 3-2
  /// Candidate lists by the target phoneme's viseme class: entries whose phoneme is of that
  /// class (the lookup table of §3.3.5), indexed by Phoneme.
  std::vector<std::vector<int32_t>> candidatesByPhoneme;
  int visemeLevel = 3;

  /// Each entry's context phonemes U(u - nl .. u + nr), clamped at its sequence's ends, for
  /// the target cost (built by buildLookup for the default 10 + 10).
  std::vector<uint8_t> contexts;
  int contextNl = -1, contextNr = -1;

  size_t size() const { return frameId.size(); }
  /// Fills candidatesByPhoneme from phoneme at the given viseme level, and the contexts.
  void buildLookup(int level);
  /// The context phonemes for extents nl, nr (contexts holds those of contextNl, contextNr).
  std::vector<uint8_t> contextsFor(int nl, int nr) const;
  /// The visual distance of Eq. 3-4 between two entries' feature vectors.
  float visualDistance(int32_t a, int32_t b) const;
  /// The kept frames of a model (mouth features and weights, its matrix and lookup level).
  static SelectionDatabase fromModel(const ModelDatabase& model);
  /// The same database without one sequence (for leave-one-out), lookup rebuilt.
  SelectionDatabase without(int32_t sequence) const;
  /// The sequence number of a sentence id, or -1.
  int32_t sequenceOf(const std::string& sentence) const;
};

enum class VisualDistance { Euclidean, Block };  ///< Eq. 3-4, Eq. 3-5

struct SelectionOptions {
  double fps = 30;            ///< output frame rate
  int nl = 10, nr = 10;       ///< coarticulation context, frames (Eq. 3-1)
  double alpha = 0.3;         ///< decay of the context weights (Eq. 3-1)
  int minLen = 5;             ///< beam (Eq. 3-3, Fig. 3.13-3.14): at least this many candidates
  int maxLen = 65;            ///< ... at most this many
  double minCost = 0.006;     ///< ... minLen while the worst kept costs no more than this
  double maxCost = 0.2;       ///< ... maxLen from this cost on
  VisualDistance distance = VisualDistance::Euclidean;
  int skipFrames = 5;         ///< p of Eq. 3-6
  double skipBase = 0.05;     ///< w_1 of Eq. 3-6; w_i = skipBase * skipGrowth^(i-1), w_p for jumps
  double skipGrowth = 3.0;
  double targetWeight = 1.0;  ///< WTC of Eq. 3-7
  double concatWeight = 1.0;  ///< WCC of Eq. 3-7

  bool isValid(std::string* why = nullptr) const;
  /// The skip cost g of Eq. 3-6 for a frame distance within one sequence (or another sequence).
  double skipCost(int frameDistance, bool sameSequence) const;
};

/// One output frame of the chosen path.
struct SelectedFrame {
  int32_t entry = -1;        ///< index into the SelectionDatabase
  int32_t sequence = -1, frame = -1;  ///< where the sample was recorded
  Phoneme target = Phoneme::Sil;
  double targetCost = 0, concatCost = 0, accumulated = 0;
};

struct SelectionResult {
  std::vector<SelectedFrame> path;  ///< one per output frame
  int64_t graphNodes = 0;           ///< candidates kept over all states
  double totalCost = 0;
  /// Segments of consecutively recorded samples (same sequence, next frame).
  int segments() const;
  double averageSegmentLength() const;
  double averageTargetCost() const;
};

/// The target phoneme of every output frame at options.fps over the timeline's phones (frames at
/// t / fps; gaps and times past the end are silence). Throws DataError without a phone tier.
std::vector<Phoneme> targetPhonemes(const LabelTimeline& timeline, double fps);

/// The search. Throws DataError for invalid options or an empty database.
SelectionResult selectUnits(const SelectionDatabase& db, const std::vector<Phoneme>& target, const SelectionOptions& options);

}  // namespace thead::core
