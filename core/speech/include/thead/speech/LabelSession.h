#pragma once
// `thead session label`: every sentence of a session aligned with its transcript (Aligner.h)
// through the resumable batch runner; writes labels/ID.phn (thesis phoneme file) and
// labels/ID.TextGrid and points the sentence at them. Where a sentence came with word
// alignments of its own (GRID .align), the aligned word boundaries are compared with them.

#include <functional>
#include <optional>
#include <vector>

#include "thead/base/Progress.h"
#include "thead/session/BatchRunner.h"
#include "thead/session/Session.h"
#include "thead/speech/Aligner.h"

namespace thead::core {

struct LabelSessionOptions {
  int jobs = 0;        ///< parallel jobs (one aligner each); 0 = one per core
  bool redo = false;   ///< align sentences labelled before again
  AlignOptions align;  ///< the aligner's options (its `speech` is replaced by the one below)
  /// Whose speech: nullopt takes the session's (Session::syntheticSpeech: the virtual
  /// talent's is synthetic), which picks the aligner's built-in boundary model.
  std::optional<SpeechKind> speech;
  bool isValid(std::string* why = nullptr) const;
};

struct LabelSessionReport {
  BatchReport batch;
  /// |aligned - given| word boundaries (seconds) of sentences with word alignments of their own.
  std::vector<double> wordBoundaryErrors;
};

/// The speech labelSession aligns as: options.speech, else the session's.
SpeechKind labelledSpeech(const Session& session, const LabelSessionOptions& options);

LabelSessionReport labelSession(Session& session, const LabelSessionOptions& options, ProgressSink& progress,
                                const std::function<void(const BatchFailure&)>& onFailure = {});

}  // namespace thead::core
