#pragma once
// Objective evaluation of unit selection (thesis §3.3.10): leave-one-out (Fig. 3.15) -- a sentence
// taken out of the database is synthesized from its own labels with the rest, and the chosen
// samples' inner lip opening is compared with the recorded one -- and parameter sweeps
// (Fig. 3.10-3.14): the evaluators over a range of one parameter.

#include <string>
#include <string_view>
#include <vector>

#include "thead/base/Progress.h"
#include "thead/synthesis/UnitSelection.h"

namespace thead::core {

struct LeaveOneOutResult {
  std::string sentence;
  std::vector<Phoneme> target;       ///< per frame (the sentence's kept frames)
  std::vector<double> recorded;      ///< inner lip opening, mm, per frame
  std::vector<double> synthesized;   ///< of the chosen samples
  std::vector<int64_t> recordedIds;  ///< model frame id of each frame of the sentence
  std::vector<int64_t> chosenIds;    ///< model frame id of the sample chosen for it
  double correlation = 0;            ///< Pearson, over frames where both are measured (NaN if undefined)
  /// A reference, not a synthesis: the correlation of the recording with the mean opening of the
  /// rest of the database's frames of the same context -- the same phoneme between the same
  /// neighbouring phonemes, in the same fifth of its duration (backing off to the phoneme and
  /// fifth, then the phoneme, where fewer than 3 frames share it): how much of the recording
  /// its phonetic context explains on this database. Not a bound: the search can beat it, and on
  /// a small database it backs off to coarse contexts (NaN if undefined).
  double contextMeanCorrelation = 0;
  double rmsMm = 0;  ///< NaN if no frame is measured
  /// m, b, p runs of the target, and those where a chosen sample within +-1 frame is closed
  /// (opening <= options.closedMm).
  int closures = 0, closuresHit = 0;
  /// The same over the runs where the recording itself shows a closed mouth within +-1 frame
  /// (the others are labelling or measuring errors the synthesis cannot be judged by).
  int recordedClosures = 0, recordedClosuresHit = 0;
  std::vector<int> missedClosures;  ///< first target frame of each closure not hit
  double averageSegmentLength = 0, averageTargetCost = 0;
  double averageJunctionDistance = 0;  ///< visual distance where segments meet
  int64_t graphNodes = 0;
  std::string pathTsv;  ///< the best path (bestPathTsv), when asked for
  /// Whether the search followed the acoustic target (the sentence's own recorded sound;
  /// SelectionOptions::acousticNeighbours) rather than the context means alone.
  bool acousticTarget = false;
};

/// Leave-one-out of one sentence of db (its sequence removed from the search); withPath fills
/// pathTsv. Where db stores acoustics (and options.acousticNeighbours > 0) the sentence's own
/// recorded sound is the acoustic target, as for synthesis from recorded audio of the talent.
/// Throws DataError for an unknown sentence.
LeaveOneOutResult leaveOneOut(const SelectionDatabase& db, const std::string& sentence, const SelectionOptions& options,
                              bool withPath = false);

/// Means over several leave-one-out results (closures summed; correlation and RMS over the
/// sentences where they are defined).
struct EvaluationReport {
  int sentences = 0;
  int correlated = 0;  ///< sentences with a defined correlation (the recording's mouth measured)
  double correlation = 0, rmsMm = 0, segmentLength = 0, targetCost = 0, junctionDistance = 0;
  double contextMeanCorrelation = 0;  ///< mean over the sentences where it is defined
  double graphNodesPerFrame = 0;
  int acousticTargets = 0;  ///< sentences searched with the acoustic target
  int closures = 0, closuresHit = 0, recordedClosures = 0, recordedClosuresHit = 0;
  double closureHitRate() const { return closures ? static_cast<double>(closuresHit) / closures : 1.0; }
  double recordedClosureHitRate() const {
    return recordedClosures ? static_cast<double>(recordedClosuresHit) / recordedClosures : 1.0;
  }
};
EvaluationReport summarize(const std::vector<LeaveOneOutResult>& results);

/// What a sweep varies (Fig. 3.10: skip weight w1; 3.11: visual weight; 3.12: database size in
/// sentences; 3.13: mincost; 3.14: maxlen; and the other knobs of the search).
enum class SweepParameter {
  Skip,
  Visual,
  Concat,
  Target,
  Alpha,
  Context,
  MinCost,
  MaxCost,
  MinLen,
  MaxLen,
  DatabaseSize,
  ClosurePenalty,
  ClosedMm,
  Trajectory,
  AcousticShare,
  AcousticNeighbours,
  AcousticTrajectory,
  Continuations
};
/// Parses "skip", "visual", "concat", "target", "alpha", "context" (nl = nr), "mincost",
/// "maxcost", "minlen", "maxlen", "dbsize", "closure", "closed", "trajectory", "acoustic" (the
/// acoustic share), "neighbours" (acoustic neighbours), "acoustic-trajectory" (its weight),
/// "continuations"; throws DataError
/// naming them.
SweepParameter sweepParameterFromName(std::string_view name);
std::string_view sweepParameterName(SweepParameter p);
/// options with the parameter set to value (DatabaseSize is applied to the database, not here).
SelectionOptions withParameter(SelectionOptions options, SweepParameter p, double value);

struct SweepPoint {
  double value = 0;
  EvaluationReport summary;
};

/// Leave-one-out of `sentences` at every value (for DatabaseSize: the left-out sentence's search
/// uses the first `value` other sentences). Reports progress per point; stops early (returning
/// the points done) when cancelled. Throws DataError for an invalid value or sentence.
std::vector<SweepPoint> sweep(const SelectionDatabase& db, const std::vector<std::string>& sentences,
                              SweepParameter parameter, const std::vector<double>& values,
                              const SelectionOptions& options, ProgressSink& progress);

}  // namespace thead::core
