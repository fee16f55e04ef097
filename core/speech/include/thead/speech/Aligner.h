#pragma once
// Forced alignment of speech to its transcript with PocketSphinx (en-us acoustic model): the
// phones, words and syllables of a recorded sentence with their times.
//
// How: the transcript's words get their pronunciations (CMUdict; Flite's letter-to-sound for
// the others; up to maxPronunciations variants each); a grammar allows exactly that sequence of
// phones, with an optional silence between words and at both ends, every phone a "word" of its
// own so the decoder reports its frames. PocketSphinx's FSG search then finds the best path
// through the audio at 5 ms frames; speech/silence boundaries move to the energy edge, and
// then every boundary moves to where a learned boundary model (BoundaryModel.h) puts it: the
// one learned from hand-labelled recordings, or for our TTS voices' audio the one learned from
// their timelines (AlignOptions::speech). A long recording is decoded with other settings
// (AlignOptions::longSeconds).

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "thead/labels/LabelTimeline.h"
#include "thead/media/Audio.h"
#include "thead/speech/BoundaryModel.h"

namespace thead::core {

struct AlignOptions {
  std::filesystem::path acousticModel = "/usr/share/pocketsphinx/model/en-us/en-us";
  std::filesystem::path dictionary = "/usr/share/pocketsphinx/model/en-us/cmudict-en-us.dict";
  bool optionalSilence = true;  ///< a pause may fall between any two words
  int maxPronunciations = 4;    ///< variants tried per word
  /// The shortest average phone (seconds; fast speech runs at ~15 phones a second): audio
  /// shorter than phones x this is refused as too short for the transcript.
  double minPhoneSeconds = 0.03;
  /// Decoder frames per second: 100 (the model's own rate) or 200. At 200 a phone may be as
  /// short as 15 ms (3 states); on the TIMIT sample that puts 72% of boundaries within 20 ms
  /// instead of 68%, on TTS audio 82-88% instead of 85-90% (docs/speech.md).
  int framesPerSecond = 200;
  /// Added to every boundary the decoder reports. A frame's analysis window (25.6 ms) starts
  /// at its nominal time, so its centre is 12.8 ms later; a boundary between two frames lies
  /// half a frame before that centre. Negative: derive it so from framesPerSecond.
  double boundaryShiftSeconds = -1;
  bool refineSilence = true;  ///< move speech/silence boundaries to the energy edge
  /// Move other boundaries to the strongest spectral change nearby. Off by default (it helps
  /// on TIMIT and hurts on TTS audio; docs/speech.md).
  bool refineSpectral = false;
  /// Move every boundary with the learned boundary model (BoundaryModel.h) after the energy
  /// refinement (its accuracy: docs/results.md).
  bool refineLearned = true;
  /// Whose speech it is: picks the built-in boundary model (BoundaryModel::builtin).
  SpeechKind speech = SpeechKind::Recorded;
  /// The boundary model's file (written by `thead align-train`); empty: the built-in one for
  /// `speech`.
  std::filesystem::path boundaryModel;
  /// Shift (seconds) added to each boundary by the class of the phone after it ("vowel",
  /// "liquid-glide", "nasal", "stop", "fricative", "affricate", "silence"), after the learned
  /// refinement: a correction for systematic early or late placement. None by default: the
  /// 18 ms later onsets of l, r, w, y that helped the decoder alone on TIMIT (+2.3 points)
  /// add 0.1 point after the learned refinement.
  std::map<std::string, double> classShifts;
  /// A recording longer than this (seconds) is decoded at 100 frames a second with beams of
  /// 1e-100 and 1e-80 (whatever framesPerSecond, beam and wordBeam say): at a sentence's
  /// settings the decoder's path through minutes of speech dies (a 10-minute recording found no
  /// alignment). Measured on ten minutes of GRID s1 (docs/speech.md). Default 60.
  double longSeconds = 60;
  double beam = 1e-60;  ///< PocketSphinx beams: wider is slower and safer
  double wordBeam = 1e-40;

  bool isValid(std::string* why = nullptr) const;
  double frameSeconds() const { return 1.0 / framesPerSecond; }
  double shiftSeconds() const { return boundaryShiftSeconds >= 0 ? boundaryShiftSeconds : 0.0128 - frameSeconds() / 2; }
};

struct AlignResult {
  LabelTimeline timeline;                   ///< phones (thesis alphabet), syllables, words
  std::vector<std::string> lettersToSound;  ///< words not in CMUdict, pronounced by rule
  /// The phones in the decoder's alphabet (CMU, lower case; "sil"), with the boundaries the
  /// decoder and the energy refinement gave, before the learned refinement and the class
  /// shifts: what `thead align-train` learns from.
  Tier decoderPhones;
};

/// The words of a transcript file's text: a TIMIT transcript's leading "start end" sample
/// numbers are dropped, any other text is returned as it is.
std::string transcriptWords(std::string_view fileText);

/// An aligner holds a loaded acoustic model; reuse it for many sentences. Not thread-safe:
/// one per thread.
class Aligner {
 public:
  /// Loads the model and dictionary. Throws IoError if they are missing.
  explicit Aligner(const AlignOptions& options = {});
  ~Aligner();
  Aligner(const Aligner&) = delete;
  Aligner& operator=(const Aligner&) = delete;

  /// Aligns audio (any rate and channel count; resampled to 16 kHz mono) with its transcript.
  /// Throws DataError for empty or silent audio, a transcript without words, audio too short
  /// for the transcript, or when no alignment is found.
  AlignResult align(const AudioBuffer& audio, std::string_view transcript);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace thead::core
