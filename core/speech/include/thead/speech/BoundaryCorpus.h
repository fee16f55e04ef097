#pragma once
// The training material of the boundary model (BoundaryModel.h): sentences spoken by the TTS
// voices, whose timelines are the truth, and folders of hand-labelled speech, each aligned by
// the aligner without its learned refinement.

#include <filesystem>
#include <string>
#include <vector>

#include "thead/base/Progress.h"
#include "thead/speech/Aligner.h"
#include "thead/speech/AlignmentEvaluation.h"
#include "thead/speech/BoundaryModel.h"
#include "thead/speech/Tts.h"

namespace thead::core {

struct BoundaryCorpusOptions {
  /// Sentences for the TTS voices to speak; empty: the built-in list
  /// (resources/corpus/boundary-training.txt, 80 sentences none of the tests use).
  std::vector<std::string> ttsSentences;
  std::vector<TtsVoice> voices{TtsVoice::Kal16, TtsVoice::Slt, TtsVoice::Rms, TtsVoice::Awb};
  /// Folders searched recursively for recordings: an audio file (.wav, .flac, .mp3) with its
  /// transcript (.txt, TIMIT's "start end text" or plain text) and phone labels (.phn: TIMIT
  /// or thesis format, or .TextGrid) of the same name.
  std::vector<std::filesystem::path> referenceFolders;
  double referenceWeight = 3.0;  ///< of a hand-labelled boundary against a TTS one
  /// Each recording is also used warped by these factors (its sample rate taken as 16 kHz x f
  /// and resampled: f > 1 shortens it and raises its formants), aligned again, its labels
  /// scaled by 1/f: a crude vocal-tract-length perturbation that shows the model more
  /// speakers than the few that were labelled. Each factor in [0.8, 1.25]; empty: none.
  std::vector<double> referenceWarps{0.9, 0.95, 1.05, 1.1};
  /// The aligner (its learned refinement and class shifts are switched off for the corpus).
  AlignOptions align;
  bool isValid(std::string* why = nullptr) const;
};

struct BoundaryCorpus {
  std::vector<BoundaryTrainingSentence> sentences;  ///< the TTS sentences first, then the recordings
  std::vector<std::string> names;                   ///< per sentence: "voice: text" or the audio file
  /// Per sentence: the folder of a recording (relative to its reference folder; "." for a
  /// recording at its top), empty for a TTS sentence. The speaker, where folders are speakers.
  std::vector<std::string> groups;
  std::vector<char> warped;           ///< per sentence: a warped copy of a recording
  std::vector<std::string> problems;  ///< recordings left out, and why
  int ttsSentences = 0, referenceSentences = 0, warpedSentences = 0;
  bool cancelled = false;
};

/// The built-in training sentences.
std::vector<std::string> builtinBoundaryTrainingSentences();

/// Cross-validation of the boundary model on the corpus's recordings: each group (folder) of
/// recordings is left out of the training in turn (its warped copies too) and scored, refined
/// by the model trained on the rest (every TTS sentence and the other groups).
struct BoundaryCrossValidation {
  struct Fold {
    std::string group;
    int sentences = 0;
    AlignmentEvaluation decoder, refined;  ///< the group's boundaries before and after refinement
  };
  std::vector<Fold> folds;
  AlignmentEvaluation decoder, refined;  ///< all folds pooled
  bool cancelled = false;
};

/// Runs the cross-validation (one training per group with `options`). Throws DataError when
/// the corpus has fewer than two groups of recordings.
BoundaryCrossValidation crossValidateBoundaryModel(const BoundaryCorpus& corpus, const BoundaryTrainOptions& options,
                                                   ProgressSink& progress);

/// Synthesizes and aligns the TTS sentences, reads and aligns the recordings. A recording that
/// cannot be read or aligned is reported in `problems` and left out; the rest go on.
BoundaryCorpus collectBoundaryCorpus(const BoundaryCorpusOptions& options, ProgressSink& progress);

}  // namespace thead::core
