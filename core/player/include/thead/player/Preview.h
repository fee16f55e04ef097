#pragma once
// What the synthesis preview (thead-preview) shows of a sentence, computed once per synthesis:
// the plan of planAnimation, and per output frame why it looks as it does -- the chosen mouth
// sample, the recorded sentence and frame it came from, its segment of consecutively recorded
// samples, the costs the search paid (Eq. 3-2, 3-7), the chosen opening against the target
// trajectory (Fig. 3.15) -- and the player's clock: which frame is shown at an audio time.

#include <string>
#include <vector>

#include "thead/player/Synthesize.h"

namespace thead::core {

/// One output frame of a preview.
struct PreviewFrame {
  double timeS = 0;                       ///< the frame's time, s (index / fps)
  int64_t mouth = -1, mouthBlend = -1;    ///< model frame ids (PlayerFrame)
  float blend = 0;                        ///< weight of mouthBlend
  std::string sentence;                   ///< where the main mouth sample was recorded
  int64_t recordedFrame = -1;             ///< ... its frame there
  int segment = -1;                       ///< index into PreviewResult::segments
  Phoneme target = Phoneme::Sil;          ///< the target phoneme at this time
  double openingMm = NAN;                 ///< the chosen samples' inner opening, blended as drawn
  double targetOpeningMm = NAN;           ///< the target trajectory (context means), NaN where none
  double targetCost = 0, concatCost = 0;  ///< of the search step the frame shows
};

/// A run of consecutively recorded samples the search chose (a segment of Fig. 3.7).
struct PreviewSegment {
  std::string sentence;
  int64_t firstRecordedFrame = 0, lastRecordedFrame = 0;
  int firstFrame = 0, lastFrame = 0;      ///< output frames showing it
  double targetCost = 0, concatCost = 0;  ///< summed over its search steps
};

struct PreviewResult {
  AnimationPlan plan;
  std::vector<PreviewFrame> frames;  ///< one per output frame (plan.frames)
  std::vector<PreviewSegment> segments;
  int closures = 0, missedClosures = 0;
  double seconds = 0;  ///< to plan it
  std::string summary() const;
};

/// Plans the synthesis of input and explains each frame. Throws DataError as planAnimation does.
PreviewResult planPreview(const TalkingHead& head, const SpeechInput& input, const SynthesisOptions& options);

/// The player's clock: the output frame shown at audio time `seconds` (floor(t x fps), so that
/// the frame shown at t is the frame of time t), clamped to the last frame; -1 for no frames.
int frameAtTime(double fps, int frameCount, double seconds);

}  // namespace thead::core
