#pragma once
// The talent's own library of head motions (thesis §3.4.2-3.4.3): for each recorded sentence,
// the pitch accents the TTS predicts for its transcript are placed on the recording (the two
// phone sequences aligned), and around each accent the recorded head angles, relative to the
// sentence's median pose, are normalized (normalizeMotion) and classified. The counts per kind
// are the talent's P(motion | accent), the thesis's 0.42 / 0.18 / 0.2 for its speakers.

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "thead/base/Progress.h"
#include "thead/database/ModelDatabase.h"
#include "thead/player/VisualProsody.h"
#include "thead/speech/Tts.h"

namespace thead::core {

struct MotionExtractionOptions {
  double halfWindowSeconds = 0.6;  ///< search for the frontal-most ends this far either side of an accent
  double minPeakDeg = 0.6;         ///< a motion smaller than this is no motion ("none")
  TtsOptions tts;                  ///< the prosody predictor
  bool isValid(std::string* why = nullptr) const;
};

struct MotionExtractionReport {
  int sentences = 0;                 ///< read
  int accents = 0;                   ///< predicted
  int placed = 0;                    ///< placed on a recording (phones matched)
  std::map<std::string, int> kinds;  ///< nod, nod+overshoot, sideways, none
  /// Control: the same measure at a random time of the same sentence for each accent -- how
  /// often a motion is found there, and the mean peak angle (degrees) at accents and there.
  int controls = 0, controlMotions = 0;
  double accentPeakDeg = 0, controlPeakDeg = 0;
  std::string summary() const;
};

/// Pitch accents of a TTS timeline placed on recorded phoneme segments of the same words: the
/// two phone sequences (silences left out) aligned by edit distance, each accent keeping its
/// phone and its place within it; accents on phones without a match are dropped.
std::vector<Seconds> transferAccentsByPhones(const LabelTimeline& tts,
                                             const std::vector<std::pair<std::string, TimeRange>>& segments);

/// The library of a model's recorded head motions. Throws DataError for invalid options.
MotionLibrary extractMotionLibrary(const ModelDatabase& model, const MotionExtractionOptions& options,
                                   ProgressSink& progress, MotionExtractionReport* report = nullptr);

}  // namespace thead::core
