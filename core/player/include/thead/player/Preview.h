#pragma once
// What the synthesis preview (thead-preview) shows of a sentence, computed once per synthesis:
// the plan of planAnimation, and per output frame why it looks as it does -- the chosen mouth
// sample, the recorded sentence and frame it came from, its segment of consecutively recorded
// samples, the costs the search paid (Eq. 3-2, 3-7), the chosen opening against the target
// trajectory (Fig. 3.15) -- and the player's clock: which frame is shown at an audio time.

#include <string>
#include <vector>

#include "thead/player/Synthesize.h"
#include "thead/synthesis/Evaluation.h"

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
  double targetOpeningMm = NAN;           ///< the context means of the target (with backoff), NaN where none
  double searchTargetMm = NAN;            ///< the trajectory the search paid to follow, NaN where none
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
  double seconds = 0;      ///< to plan it
  bool cancelled = false;  ///< stopped by its ProgressSink: nothing to show
  std::string summary() const;
};

/// Plans the synthesis of input and explains each frame. Throws DataError as planAnimation does;
/// progress, if given, hears planAnimation's stages and may cancel between them (the result
/// comes back with cancelled set and no frames).
PreviewResult planPreview(const TalkingHead& head, const SpeechInput& input, const SynthesisOptions& options,
                          ProgressSink* progress = nullptr);

/// The player's clock: the output frame shown at audio time `seconds` (floor(t x fps), so that
/// the frame shown at t is the frame of time t), clamped to the last frame; -1 for no frames.
int frameAtTime(double fps, int frameCount, double seconds);

}  // namespace thead::core

namespace thead::core {

/// A recorded sentence against its synthesis (the leave-one-out of `thead evaluate`, for one
/// sentence, to be seen): the sentence synthesized from its own labels (and, where the model
/// stores its frames' sound, its own sound as the acoustic target) with itself left out of the
/// search; per recorded frame the recording as the model holds it (its base frame and its own
/// mouth) and the synthesis (the same base frame, the chosen mouth), and the figures.
struct RecordingComparison {
  LeaveOneOutResult evaluation;                    ///< correlation, RMS, closures, per-frame openings and ids
  double fps = 25;                                 ///< the recording's frame rate
  std::vector<PlayerFrame> recorded, synthesized;  ///< one per frame of the sentence (2.5D)
  /// The recording's sound over the sentence's frames (sample 0 at its first frame, the session's
  /// A/V offset applied), read from the session the model was built from (where the build left
  /// it, else a folder of its name beside the model); empty when neither holds it (soundNote
  /// says why).
  AudioBuffer sound;
  std::string soundNote;  ///< where the sound came from, or why there is none
  std::string summary() const;
};

/// Throws DataError for a sentence the model does not have, or a model without base-face crops.
RecordingComparison compareWithRecording(const TalkingHead& head, const std::string& sentence,
                                         const SelectionOptions& options);
/// The same from a leave-one-out already made (leaveOneOut over head.selection(), as `thead
/// evaluate` makes it): the frames and the sound, no second search.
RecordingComparison compareWithRecording(const TalkingHead& head, LeaveOneOutResult evaluation);

/// What writeComparisonVideo wrote.
struct ComparisonVideoReport {
  int64_t frames = 0;
  double fps = 25;
  bool withSound = false;
  bool cancelled = false;  ///< nothing written
  double seconds = 0;      ///< wall time
};

/// Writes the comparison side by side as an MP4 (H.264 + AAC): the recording on the left, the
/// synthesis on the right, each captioned, at the recording's frame rate, with the recording's
/// sound where the comparison has it. The file appears only when complete (cancel: none).
/// Throws IoError where it cannot be written.
ComparisonVideoReport writeComparisonVideo(const TalkingHead& head, const RecordingComparison& comparison,
                                           const std::filesystem::path& out, ProgressSink& progress);

}  // namespace thead::core
