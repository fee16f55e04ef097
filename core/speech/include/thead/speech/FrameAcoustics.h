#pragma once
// The sound at each video frame, for the acoustic target of unit selection (beyond the thesis;
// SelectionOptions::acousticNeighbours): what the recording sounded like while a frame's mouth
// was filmed, so that a target given as recorded audio of the talent can ask for samples that
// sounded alike.

#include <array>
#include <vector>

#include "thead/media/Audio.h"

namespace thead::core {

/// Per video frame: the 13 mel cepstra of BoundaryCepstra (20 ms windows every 2.5 ms, the
/// utterance's mean removed, c0 = log energy) averaged over the windows centred within 40 ms of
/// a point 20 ms after the frame's time (the middle of a 25 fps frame's exposure).
struct FrameAcoustics {
  static constexpr int kCoefficients = 13;
  static constexpr double kCentreSeconds = 0.020;  ///< the window's centre after the frame time
  static constexpr double kHalfSpanSeconds = 0.040;
  using Vector = std::array<float, kCoefficients>;
  std::vector<Vector> frames;  ///< one per requested time; zeros past the audio's end
};

/// The acoustics at each frame time (seconds from the audio's start). Any rate and channel count
/// (resampled to 16 kHz mono). Audio shorter than one 20 ms window gives zeros.
FrameAcoustics frameAcoustics(const AudioBuffer& audio, const std::vector<double>& frameTimes);

}  // namespace thead::core
