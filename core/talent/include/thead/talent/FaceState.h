#pragma once
// What the virtual talent's face does at one instant: head pose, mouth shape, lids and gaze.

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "thead/geometry/Pose.h"  // HeadMotion

namespace thead::core {

/// Mouth articulation in the head frame (mm). Lip heights are the inner lip contour's
/// midpoints above (upper) and below (lower) the neutral mouth centre; the lip gap is their
/// sum, zero for a closed mouth.
struct MouthShape {
  double widthMm = 50;      ///< corner to corner
  double upperLipMm = 0;    ///< inner upper lip above the centre line
  double lowerLipMm = 0;    ///< inner lower lip below the centre line
  double protrusionMm = 0;  ///< lips forward (rounding)
  double jawMm = 0;         ///< chin drop
  double smile = 0;         ///< 0 neutral .. 1 a full smile: corners out and up (an expression, §3.4.6)
  double gapMm() const { return upperLipMm + lowerLipMm; }
};

struct FaceState {
  HeadMotion head;
  MouthShape mouth;
  double eyeOpen = 1;       ///< lid opening, 1 open .. 0 closed (a blink)
  glm::dvec2 gazeDeg{0.0};  ///< eye globe turn: yaw (+ towards the talent's left), pitch (+ up)
};

}  // namespace thead::core
