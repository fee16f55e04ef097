#pragma once
// Blinks (thesis §3.4.5, Fig. 3.20): a probabilistic state machine open -> closing -> closed ->
// opening -> open (or, now and then, straight into a second blink), each state held for a
// random time. Each state is rendered with eye samples of the model chosen by their lid
// opening (EyeSamples): a recorded blink played state by state, and while open, recorded runs
// of open eyes, which carry the talent's own small gaze saccades.

#include <cstdint>
#include <string>
#include <vector>

#include <glm/vec2.hpp>

#include "thead/database/ModelDatabase.h"

namespace thead::core {

enum class EyeState : uint8_t { Open, Closing, Closed, Opening };

struct BlinkOptions {
  double meanIntervalSeconds = 3.5;  ///< mean time between blinks (the thesis's talent: 3-4 s)
  double minOpenSeconds = 0.6;       ///< no blink sooner than this after the last
  double closingSeconds = 0.07, closedSeconds = 0.05, openingSeconds = 0.13;  ///< mean phase lengths
  double doubleBlinkProbability = 0.1;
  bool enabled = true;  ///< false: the eyes stay open (a preview without blinks). Default on.
  bool isValid(std::string* why = nullptr) const;
};

struct EyeFrame {
  EyeState state = EyeState::Open;
  double openness = 1;  ///< 1 open .. 0 closed
};

/// The state machine run over frames at fps (same seed, same blinks).
std::vector<EyeFrame> blinkSequence(int frames, double fps, uint64_t seed, const BlinkOptions& options = {});

/// Gaze (thesis §3.4.5, Fig. 3.21): an imaginary gaze point that rests on the interlocutor (the
/// camera) or, now and then, on a desk point, jumping between them in short saccades, with
/// small random saccades around the point it rests on.
struct GazeOptions {
  double awayProbability = 0.25;  ///< a fixation on the desk rather than the interlocutor
  glm::dvec2 deskDeg{8, -14};     ///< the desk point (yaw + towards the talent's left, pitch + up)
  double fixationMinSeconds = 0.6, fixationMaxSeconds = 2.5;
  double deskMaxSeconds = 1.0;        ///< looks at the desk are short
  double microSaccadeDeg = 1.2;       ///< spread of the small saccades around the point
  double microSaccadeSeconds = 0.35;  ///< mean time between them
  double saccadeSeconds = 0.04;       ///< a saccade's duration
  bool isValid(std::string* why = nullptr) const;
};

/// The eye-globe turn (yaw, pitch in degrees) at each frame (same seed, same gaze).
std::vector<glm::dvec2> gazeSequence(int frames, double fps, uint64_t seed, const GazeOptions& options = {});

/// The model's eye samples by lid opening.
class EyeSamples {
 public:
  /// From the model's kept frames that have a measured lid gap. Throws DataError when fewer
  /// than 10 frames have one.
  explicit EyeSamples(const std::vector<ModelFrame>& frames);
  /// Model frame ids of the eye samples for each frame of a blink sequence (both eyes from one
  /// recorded frame), advancing through recorded open runs and recorded blinks.
  std::vector<int64_t> choose(const std::vector<EyeFrame>& sequence, double fps, uint64_t seed) const;
  double openMm() const { return openMm_; }
  double closedMm() const { return closedMm_; }
  size_t openRuns() const { return runs_.size(); }
  size_t blinks() const { return blinks_.size(); }

 private:
  struct Run {
    std::vector<int64_t> ids;
    std::vector<double> times;
  };
  std::vector<Run> runs_;  // open eyes, consecutive frames of a sentence
  struct Blink {
    std::vector<int64_t> ids;
    std::vector<double> openness;
    size_t closedAt = 0;
  };
  std::vector<Blink> blinks_;
  double openMm_ = 0, closedMm_ = 0;
};

}  // namespace thead::core
