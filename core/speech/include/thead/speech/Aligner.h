#pragma once
// Forced alignment of speech to its transcript with PocketSphinx (en-us acoustic model): the
// phones, words and syllables of a recorded sentence with their times.
//
// How: the transcript's words get their pronunciations (CMUdict; Flite's letter-to-sound for
// the others; up to maxPronunciations variants each); a grammar allows exactly that sequence of
// phones, with an optional silence between words and at both ends, every phone a "word" of its
// own so the decoder reports its frames. PocketSphinx's FSG search then finds the best path
// through the audio at 10 ms frames.

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "thead/labels/LabelTimeline.h"
#include "thead/media/Audio.h"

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
  /// instead of 68%, on TTS audio 82-88% instead of 85-90% (see the note).
  int framesPerSecond = 200;
  /// Added to every boundary the decoder reports. A frame's analysis window (25.6 ms) starts
  /// at its nominal time, so its centre is 12.8 ms later; a boundary between two frames lies
  /// half a frame before that centre. Negative: derive it so from framesPerSecond.
  double boundaryShiftSeconds = -1;
  bool refineSilence = true;    ///< move speech/silence boundaries to the energy edge
  /// Move other boundaries to the strongest spectral change nearby. Off by default: on TIMIT it
  /// gains 2 points within 20 ms, on TTS audio it loses 4 (see the note).
  bool refineSpectral = false;
  /// Shift (seconds) added to each boundary by the class of the phone after it ("vowel",
  /// "liquid-glide", "nasal", "stop", "fricative", "affricate", "silence"): a boundary
  /// correction for the decoder's systematic early or late placement. The default moves the
  /// onsets of l, r, w, y 18 ms later: the decoder puts them early in real speech by 17-21 ms
  /// (each half of the TIMIT sample's speakers; learned on one half it gains 2.3 points within
  /// 20 ms on the other). On TTS audio it is neutral to slightly worse (see the note).
  std::map<std::string, double> classShifts{{"liquid-glide", 0.018}};
  double beam = 1e-60;          ///< PocketSphinx beams: wider is slower and safer
  double wordBeam = 1e-40;

  bool isValid(std::string* why = nullptr) const;
  double frameSeconds() const { return 1.0 / framesPerSecond; }
  double shiftSeconds() const { return boundaryShiftSeconds >= 0 ? boundaryShiftSeconds : 0.0128 - frameSeconds() / 2; }
};

struct AlignResult {
  LabelTimeline timeline;                   ///< phones (thesis alphabet), syllables, words
  std::vector<std::string> lettersToSound;  ///< words not in CMUdict, pronounced by rule
};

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
