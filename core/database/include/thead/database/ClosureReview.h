#pragma once
// The closure check of thesis §4.1.1-4.2: every bilabial closure (m, b, p) of a model's labels
// against the visual channel -- does the recorded lip opening close within the labelled
// segment? -- worst first, with the correction the thesis planned to automate: the segment
// moved onto the frames where the lips are closed. `thead closures` and the closure corrector
// app show these; applying corrections goes through ModelDatabase::moveBoundaries (one
// transaction with its history entry, undoable).

#include <compare>
#include <filesystem>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "thead/base/Time.h"
#include "thead/database/ModelDatabase.h"
#include "thead/phonetics/Phoneme.h"

namespace thead::core {

struct ClosureReviewOptions {
  double closedMm = 1.0;        ///< an inner-lip opening at most this is closed lips (the selection's closedMm)
  double openMm = 4.0;          ///< confidence falls to 0 at this opening
  double searchSeconds = 0.15;  ///< a suggestion may move a closure's boundaries this far
  std::string sentence;         ///< only this sentence; empty: all
  bool isValid(std::string* why = nullptr) const;
};

struct ClosureReview {
  std::string sentence;
  int index = 0;  ///< the segment's index in its sentence
  Phoneme phoneme = Phoneme::M;
  TimeRange labelled;
  double minOpeningMm = 0;  ///< smallest measured opening of the frames within the segment (NaN: none measured)
  double confidence =
      0;  ///< that the lips are closed within it: 1 at <= closedMm, 0 at >= openMm; NaN: no frame measured
  bool measured() const { return confidence == confidence; }
  std::optional<TimeRange> suggested;  ///< the segment moved onto the closed frames nearby
  double suggestedConfidence = 0;
  /// A suggestion that makes the closure more certain.
  bool hasSuggestion() const { return measured() && suggested && suggestedConfidence > confidence; }
};

/// Every m, b, p segment of the model's kept sentences, the least confident first (those
/// whose frames the analysis did not measure last, with a NaN confidence). Throws
/// DataError for invalid options.
std::vector<ClosureReview> reviewClosures(const ModelDatabase& model, const ClosureReviewOptions& options = {});

/// The boundary moves that apply a review's suggestion (in an order that keeps every move
/// inside its two segments); empty without a suggestion.
std::vector<BoundaryMove> correctionMoves(const ModelDatabase& model, const ClosureReview& review);

struct ClosureCorrectionResult {
  int closures = 0;                ///< closures moved onto closed lips
  size_t boundaries = 0;           ///< boundary moves in the edit
  std::string description;         ///< the history entry's text
  std::optional<EditResult> edit;  ///< the one edit; nullopt: no suggestion reached the confidence, nothing changed
};

/// Applies, as one undoable edit (ModelDatabase::moveBoundaries), the suggestion of every
/// review below `confidence` whose suggestion reaches it (what `thead closures --apply-above`
/// and the corrector's "Accept all" do). skip, if set, leaves a review alone (one the
/// technician rejected). Throws what moveBoundaries throws (nothing changed then).
ClosureCorrectionResult applyClosureSuggestions(ModelDatabase& model, const std::vector<ClosureReview>& reviews,
                                                double confidence,
                                                const std::function<bool(const ClosureReview&)>& skip = {});

/// A closure's place in the model: its sentence and the segment's index in it.
struct ClosureKey {
  std::string sentence;
  int index = 0;
  friend auto operator<=>(const ClosureKey&, const ClosureKey&) = default;
};
inline ClosureKey keyOf(const ClosureReview& r) { return {r.sentence, r.index}; }

/// The closures a technician rejected in the closure corrector (left as labelled: neither the
/// corrector's "Accept all" nor `thead closures --apply-above` moves them), kept in the model
/// folder beside the catalog. Format thead-closure-review, version 1:
/// {"format", "version", "rejected": [{"sentence", "index"}, ...]}.
inline constexpr const char* kClosureRejectionsFile = "closure-review.json";

/// Reads MODEL/closure-review.json; none when the file is absent. Throws DataError naming the
/// file (and what to do: delete it to start afresh) for a file that is not such a list, IoError
/// when it cannot be read.
std::set<ClosureKey> readClosureRejections(const std::filesystem::path& modelDir);
/// Writes MODEL/closure-review.json atomically. Throws IoError.
void writeClosureRejections(const std::filesystem::path& modelDir, const std::set<ClosureKey>& rejected);

}  // namespace thead::core
