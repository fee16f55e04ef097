#pragma once
// The virtual talent's non-speech motion: head movement (a base of random sinusoids per angle
// and translation, and nods at pitch accents, thesis §3.4.2-3.4.3), blinks (a random process of
// closing, closed and opening phases, Fig. 3.20) and gaze (saccades between the camera and a
// desk point, Fig. 3.21). Deterministic for a seed.

#include <cstdint>
#include <string>
#include <vector>

#include "thead/base/Random.h"
#include "thead/base/Time.h"
#include "thead/talent/FaceState.h"

namespace thead::core {

struct MotionOptions {
  double maxAngleDeg = 10;            ///< no angle beyond this
  glm::dvec3 swayDeg{1.5, 2.5, 1.0};  ///< amplitude of the base motion per angle (degrees)
  glm::dvec3 swayMm{2.0, 1.5, 3.0};   ///< amplitude of the shoulder shift (mm)
  double nodDeg = 4;                  ///< nod amplitude at a pitch accent
  double nodSeconds = 0.45;           ///< nod duration
  double blinkIntervalSeconds = 3.5;  ///< mean time between blinks
  double blinkCloseSeconds = 0.08, blinkClosedSeconds = 0.05, blinkOpenSeconds = 0.15;
  double gazeAwayProbability = 0.25;  ///< a fixation on the desk rather than the camera
  glm::dvec2 deskGazeDeg{6, -12};     ///< where the desk point is (yaw, pitch)
  bool isValid(std::string* why = nullptr) const;
};

/// Face states (head, lids, gaze; the mouth left neutral) at each time. accents: times of
/// pitch accents, where the head nods.
std::vector<FaceState> generateMotion(const std::vector<Seconds>& times, const std::vector<Seconds>& accents,
                                      uint64_t seed, const MotionOptions& options = {});

}  // namespace thead::core
