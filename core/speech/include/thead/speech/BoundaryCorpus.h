#pragma once
// The training material of the boundary model (BoundaryModel.h): sentences spoken by the TTS
// voices, whose timelines are the truth, and folders of hand-labelled speech, each aligned by
// the aligner without its learned refinement.

#include <filesystem>
#include <string>
#include <vector>

#include "thead/base/Progress.h"
#include "thead/speech/Aligner.h"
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
  /// The aligner (its learned refinement and class shifts are switched off for the corpus).
  AlignOptions align;
  bool isValid(std::string* why = nullptr) const;
};

struct BoundaryCorpus {
  std::vector<BoundaryTrainingSentence> sentences;  ///< the TTS sentences first, then the recordings
  std::vector<std::string> names;     ///< per sentence: "voice: text" or the audio file
  std::vector<std::string> problems;  ///< recordings left out, and why
  int ttsSentences = 0, referenceSentences = 0;
  bool cancelled = false;
};

/// The built-in training sentences.
std::vector<std::string> builtinBoundaryTrainingSentences();

/// Synthesizes and aligns the TTS sentences, reads and aligns the recordings. A recording that
/// cannot be read or aligned is reported in `problems` and left out; the rest go on.
BoundaryCorpus collectBoundaryCorpus(const BoundaryCorpusOptions& options, ProgressSink& progress);

}  // namespace thead::core
