#pragma once
// Unit selection for the mouth (thesis §3.3.3-3.3.8): for every output frame, the database sample
// that keeps the lips in sync (target cost, Eq. 3-1, 3-2, over the phonetic context with the
// talent's viseme distance matrix) and the animation smooth (concatenation cost, Eq. 3-4..3-6),
// by a Viterbi search over a graph pruned to the beam of Eq. 3-3, weighted as in Eq. 3-7.
// Departures, each measured (README): the arc from a sample to its recorded successor costs
// nothing (g = 0 and no visual distance), since consecutively recorded frames are smooth
// whatever the features say; a closure constraint (SelectionOptions::closurePenalty) makes the
// lips close within every m, b, p where the database has a closed sample; the search runs at
// the recording's frame rate (the animation script resamples to the output rate); a target
// trajectory of the lip opening, from the context means or, for a recording of the talent, from
// the database frames that sounded like it (acousticOpeningTarget); the recorded successors of
// the best partial paths join each frame's beam (SelectionOptions::continuations).

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "thead/database/VisualStats.h"
#include "thead/labels/LabelTimeline.h"
#include "thead/phonetics/Phoneme.h"

namespace thead::core {

class ModelDatabase;
struct ModelFrame;

/// What the search needs of a model, in flat arrays (one entry per kept mouth sample, in
/// recording order).
struct SelectionDatabase {
  std::vector<int64_t> frameId;   ///< the model's frame id
  std::vector<int32_t> sequence;  ///< recorded sequence (sentence) number
  std::vector<int32_t> frame;     ///< frame number in its sequence
  std::vector<uint8_t> phoneme;   ///< Phoneme index
  /// Inner lip opening, mm (NaN if not measured): which samples show a closed mouth (the
  /// closure constraint) and the evaluation.
  std::vector<float> opening;
  std::vector<std::string> sequenceNames;  ///< sentence id of each sequence number
  /// Beyond the thesis: the sound of each entry for the acoustic target (acousticOpeningTarget):
  /// the model's 13 mel cepstra (FrameAcoustics) of its frame and of the kAcousticReach recorded
  /// frames either side (clamped at the sentence's ends), each coefficient standardized over the
  /// database (acousticMean, acousticScale): kAcousticDims values an entry, NaN for an entry whose
  /// frame has none. Empty when the model stores no acoustics.
  static constexpr int kAcousticCoefficients = 13, kAcousticReach = 2;
  static constexpr int kAcousticDims = kAcousticCoefficients * (2 * kAcousticReach + 1);
  using AcousticFrame = std::array<float, kAcousticCoefficients>;
  std::vector<float> acoustics;
  AcousticFrame acousticMean{}, acousticScale{};
  bool hasAcoustics() const { return !acoustics.empty(); }
  /// A target's sound (one AcousticFrame per target frame, at fps) laid out as the entries'
  /// are: kAcousticDims values a frame. Assertion: hasAcoustics().
  std::vector<float> stackAcoustics(const std::vector<AcousticFrame>& frames) const;
  double fps = 30;  ///< the recording's frame rate: the search runs at it
  int featureCount = 0;
  std::vector<float> features;     ///< featureCount per entry: standardized, weighted visual features
  VisemeDistanceMatrix distances;  ///< M of Eq. 3-2

  /// The lookup table of §3.3.5: per viseme class the entries whose phoneme is of that class,
  /// with their context phonemes U(u - nl .. u + nr) (clamped at their sequence's ends) laid
  /// out position by position, so that the target cost runs over contiguous bytes.
  /// Entries of equal context (long silences, mostly) form one group: its cost is computed once.
  struct CandidateList {
    std::vector<int32_t> entries;       ///< every entry of the class, ascending
    std::vector<uint8_t> contexts;      ///< (nl + nr + 1) rows of groups() bytes: each group's context
    std::vector<uint32_t> groupStart;   ///< groups() + 1 offsets into groupEntries
    std::vector<int32_t> groupEntries;  ///< each group's entries, ascending within a group
    size_t groups() const { return groupStart.empty() ? 0 : groupStart.size() - 1; }
  };
  std::vector<CandidateList> lists;
  std::vector<uint8_t> contexts;  ///< the same contexts entry by entry (nl + nr + 1 each), for single look-ups
  std::array<int16_t, kPhonemeCount> listOf{};  ///< each phoneme's list; every entry where its class has none
  int visemeLevel = 3;
  int contextNl = 13, contextNr = 13;  ///< the extents the lists' contexts are laid out for
  /// The mean opening (mm) and count of the entries of each context (contextKeys()), at each
  /// of its three levels: the target trajectory of SelectionOptions::trajectoryWeight and the
  /// evaluation's reference. Built by buildLookup().
  std::array<std::unordered_map<uint32_t, std::pair<float, int>>, 3> contextOpening;
  /// The mean opening of a context (keys of contextKeys()): the finest level that at least
  /// three entries share (its index into level, if given); NaN if none.
  float meanOpening(const std::array<uint32_t, 3>& key, int* level = nullptr) const;

  size_t size() const { return frameId.size(); }
  /// Builds the lists at the given viseme level for context extents nl, nr.
  void buildLookup(int level, int nl = 13, int nr = 13);
  /// The candidates of a target phoneme (entries of its viseme class).
  const std::vector<int32_t>& candidates(Phoneme p) const { return lists[listOf[index(p)]].entries; }
  /// The visual distance of Eq. 3-4 between two entries' feature vectors.
  float visualDistance(int32_t a, int32_t b) const;
  /// The kept frames of a model (mouth features and weights, its matrix and lookup level, the
  /// frame rate of its sentences). Throws DataError if its sentences have different rates.
  static SelectionDatabase fromModel(const ModelDatabase& model);
  /// The same from the model's frames as ModelDatabase::frames() gives them (all of them, in its
  /// order), for a caller that has read them already.
  static SelectionDatabase fromModel(const ModelDatabase& model, const std::vector<ModelFrame>& frames);
  /// The same database without one sequence (for leave-one-out), lookup rebuilt.
  SelectionDatabase without(int32_t sequence) const;
  /// The same database with only the first `count` sequences other than `except`.
  SelectionDatabase firstSequences(int count, int32_t except = -1) const;
  /// The sequence number of a sentence id, or -1.
  int32_t sequenceOf(const std::string& sentence) const;
};

/// The context of each frame of a phoneme sequence (one sequence, per frame), at three levels:
/// (previous phoneme, phoneme, next phoneme, fifth of the phoneme's run), (phoneme, fifth),
/// (phoneme); appended to out.
void contextKeys(const uint8_t* phonemes, size_t count, std::vector<std::array<uint32_t, 3>>& out);

enum class VisualDistance { Euclidean, Block };  ///< Eq. 3-4, Eq. 3-5

/// Which vector kernels the search runs. Every choice selects the same paths; the narrower ones
/// are for comparisons and tests.
enum class SelectionKernels {
  Best,    ///< the widest the processor has: AVX-512 BW (a 16-bit screen), AVX-512, else plain loops
  Avx512,  ///< at most AVX-512 F (no 16-bit screen)
  Plain,   ///< the plain loops
};
/// "best", "avx512", "plain".
std::optional<SelectionKernels> selectionKernelsFromName(std::string_view name);

/// The search's parameters. Each default was chosen by the sweeps of `thead evaluate --sweep`
/// on GRID s1 and the virtual talent; docs/synthesis.md gives the figures behind each.
struct SelectionOptions {
  /// Coarticulation context, frames at the recorded rate either side (Eq. 3-1; the thesis: 10).
  int nl = 13, nr = 13;
  double alpha = 0.3;      ///< decay of the context weights (Eq. 3-1)
  int minLen = 5;          ///< beam (Eq. 3-3, Fig. 3.13-3.14): at least this many candidates
  int maxLen = 40;         ///< ... at most this many
  double minCost = 0.006;  ///< ... minLen while the worst kept costs no more than this
  double maxCost = 0.2;    ///< ... maxLen from this cost on
  VisualDistance distance = VisualDistance::Euclidean;
  /// Weight of the visual distance f in CC (Fig. 3.11; the thesis's optimum was 0.25).
  double visualWeight = 0.75;
  int skipFrames = 5;  ///< p of Eq. 3-6
  /// w_1 of Eq. 3-6 (the skip weight of Fig. 3.10); w_i = skipBase * skipGrowth^(i-1), w_p for
  /// jumps to another sequence.
  double skipBase = 0.015;
  double skipGrowth = 3.0;
  double targetWeight = 1.0;  ///< WTC of Eq. 3-7
  double concatWeight = 1.0;  ///< WCC of Eq. 3-7
  /// Closure constraint (beyond the thesis, which leaves missed closures to the technician):
  /// within each m, b, p of the target (one frame either side included; two runs one frame apart
  /// each keep a window of their own, the frame between going to the first) the path must pass a
  /// sample whose opening is at most closedMm (mm), or pay closurePenalty; the best
  /// closedCandidates closed samples join the beam at those frames. The default penalty is
  /// far above any other cost (a closure is made wherever the database has one); 0 turns it off.
  double closurePenalty = 100.0;
  double closedMm = 1.0;
  int closedCandidates = 5;
  /// Beyond the thesis: a target trajectory of the lip opening -- per target frame the mean
  /// opening of the database's frames of its context (SelectionDatabase::meanOpening) where
  /// three or more frames share the whole context (triphone and fifth), smoothed 1-2-1 -- and a
  /// cost of this much per mm a candidate's opening is off it, added to each node of the beam
  /// (the beam itself is Eq. 3-3's). It applies where the search follows the context means (a
  /// TTS target); acousticTrajectoryWeight where it follows the acoustic target. 0: off (the
  /// thesis's search).
  double trajectoryWeight = 0.9;
  /// Beyond the thesis: the acoustic target. Where the target comes with its sound (recorded
  /// audio of the talent; SelectionDatabase::stackAcoustics) and the model stores its frames'
  /// sound, the trajectory of each target frame is acousticShare times the weighted mean
  /// opening of the acousticNeighbours entries of the same phoneme whose sound (80 ms of
  /// cepstra at 5 frames) is nearest -- for a silence: among the silences between the same
  /// phonemes, and nearest also in its place in the silence -- plus the rest times the context
  /// mean, smoothed 1-2-1 (acousticOpeningTarget). 0 neighbours: off.
  int acousticNeighbours = 20;
  double acousticShare = 0.9;
  /// The trajectory weight (per mm) where the search follows the acoustic target: it says more
  /// of the mouth than the context means, so it is followed harder.
  double acousticTrajectoryWeight = 2.4;
  /// Beyond the thesis: continuations. At each frame the recorded successors of the samples
  /// that end the `continuations` best partial paths join the beam of Eq. 3-3 (where not in
  /// it), with their own target costs: a recorded run that follows the target goes on past
  /// the frames where its samples fell out of the beam. A successor must be of the target
  /// frame's viseme class (the lookup table of §3.3.5) unless the search follows an opening
  /// target (a recording's labels are the aligner's; its sound says when the mouth moves).
  /// 0: off (the thesis's graph).
  int continuations = 10;
  SelectionKernels kernels = SelectionKernels::Best;  ///< the vector kernels (the paths are the same)

  bool isValid(std::string* why = nullptr) const;
  /// The skip cost g of Eq. 3-6 for a frame distance within one sequence (or another sequence).
  double skipCost(int frameDistance, bool sameSequence) const;
};

/// One frame of the chosen path (at the database's frame rate).
struct SelectedFrame {
  int32_t entry = -1;                 ///< index into the SelectionDatabase
  int32_t sequence = -1, frame = -1;  ///< where the sample was recorded
  Phoneme target = Phoneme::Sil;
  double targetCost = 0;   ///< TC of Eq. 3-2
  double concatCost = 0;   ///< CC = visual weight x f + g from the previous frame (0 at the first)
  double accumulated = 0;  ///< the path's cost up to here (Eq. 3-7)
};

struct SelectionResult {
  std::vector<SelectedFrame> path;  ///< one per target frame
  int64_t graphNodes = 0;           ///< candidates kept over all states
  double totalCost = 0;
  int closureWindows = 0;           ///< m, b, p runs of the target the constraint watched
  std::vector<int> missedClosures;  ///< first frame of each window the path passes open
  /// The opening trajectory the search paid to follow (mm per target frame: the opening target,
  /// or the smoothed context means; NaN where it had none, all NaN when the weight is 0).
  std::vector<float> trajectory;
  /// Segments of consecutively recorded samples (same sequence, next frame).
  int segments() const;
  double averageSegmentLength() const;
  double averageTargetCost() const;
};

/// The acoustic target trajectory of SelectionOptions::acousticNeighbours: per target frame an
/// opening (mm; NaN where neither the sound nor the context says anything), for selectUnits'
/// openingTarget. targetAcoustics: stackAcoustics of the target's sound (kAcousticDims a frame).
/// Throws DataError if the database has no acoustics or the sizes disagree.
std::vector<float> acousticOpeningTarget(const SelectionDatabase& db, const std::vector<Phoneme>& target,
                                         const std::vector<float>& targetAcoustics, const SelectionOptions& options);

/// The target phoneme of every frame at fps over the timeline's phones (frames at t / fps; gaps
/// and times past the end are silence). Throws DataError without a phone tier.
std::vector<Phoneme> targetPhonemes(const LabelTimeline& timeline, double fps);

/// The kernels SelectionOptions::kernels runs on this processor: "avx512bw (...)", "avx512" or
/// "plain".
const char* unitSelectionKernel(SelectionKernels requested = SelectionKernels::Best);

/// The search over a target given per frame at db.fps (the recorded rate, so that "the next
/// recorded frame" keeps its meaning; the animation script resamples to the output rate).
/// openingTarget (one value a target frame, mm, NaN for none): the trajectory the nodes pay
/// SelectionOptions::acousticTrajectoryWeight a mm to follow, instead of the context means (e.g.
/// acousticOpeningTarget). Throws DataError for invalid options, an empty database or an
/// openingTarget of another length.
SelectionResult selectUnits(const SelectionDatabase& db, const std::vector<Phoneme>& target,
                            const SelectionOptions& options, const std::vector<float>* openingTarget = nullptr);

}  // namespace thead::core
