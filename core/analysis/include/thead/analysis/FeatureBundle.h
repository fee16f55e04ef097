#pragma once
// The talent's 3D feature points from the analysis of a session, when there is no scan (beyond
// the thesis, which assumes one): a bundle adjustment of the points' positions in the head frame
// and every frame's pose against the feature points the analysis found, with the head model's
// points as the prior. The video cannot tell the head's size from its distance, so the prior
// sets the size and the frame; what the frames at many poses tell is the points' shape (how far
// the nose stands out of the eye plane, how wide the eyes are against the nostrils).

#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "thead/analysis/FaceTrack.h"
#include "thead/base/Progress.h"
#include "thead/geometry/Camera.h"

namespace thead::core {

struct FeatureBundleOptions {
  /// The points adjusted: those rigid with the skull (the mouth's move with speech).
  std::vector<std::string> points{"eye-left-outer",   "eye-left-inner",  "eye-right-inner", "eye-right-outer",
                                  "nostril-left",     "nostril-right",   "brow-left-inner", "brow-left-outer",
                                  "brow-right-inner", "brow-right-outer"};
  /// Standard deviation of the prior on each coordinate, mm: how far a talent's point may be
  /// from the head model's without strong evidence.
  double priorMm = 6.0;
  /// Frames used, spread over the session (the found ones whose points are all there).
  int maxFrames = 4000;
  /// Alternations of pose and point updates.
  int iterations = 12;
  /// An observation further than this from its reprojection (after the first pass) is left out.
  double outlierPx = 4.0;
  /// The standard deviation of an observation, pixels (weighs the prior against the frames).
  double observationPx = 1.0;
  /// Keeps each left/right pair ("-left-" / "-right-" in the names) mirror images across the
  /// head's midplane: a face is nearly symmetric, and with the few degrees a talent turns the
  /// depths are weakly seen, so a point's asymmetric detection bias would otherwise become depth.
  bool symmetric = true;
  bool isValid() const;
};

struct FeatureBundleResult {
  std::vector<std::string> names;
  std::vector<glm::dvec3> prior;   ///< mm, head frame
  std::vector<glm::dvec3> points;  ///< mm, head frame: the adjusted ones
  size_t frames = 0, observations = 0, outliers = 0;
  double rmsBeforePx = 0, rmsAfterPx = 0;  ///< reprojection error with the prior's points and the adjusted ones
  double poseSpreadDeg = 0;                ///< standard deviation of the frames' turns (yaw and pitch)
  bool cancelled = false;
};

/// Adjusts the points of options.points over the found frames of the tracks (their pointNames
/// must hold the points), seen by camera; prior gives each point's head-model position, in the
/// order of options.points. Throws DataError when fewer than 30 frames have every point.
FeatureBundleResult adjustFeaturePoints(const std::vector<FaceTrack>& tracks, const CameraIntrinsics& camera,
                                        const std::vector<glm::dvec3>& prior, const FeatureBundleOptions& options = {},
                                        ProgressSink* progress = nullptr);

}  // namespace thead::core
