#pragma once
// Head pose from feature points (thesis §2.6.3): DeMenthon and Davis's POSIT -- pose from a
// scaled orthographic projection, refined iteratively towards the perspective one (Eq. 2-6..2-8)
// -- with Oberkampf, DeMenthon and Davis's variant for coplanar points (Eq. 2-9..2-11): the
// two mirror solutions are both kept at the first iteration and each branch keeps the better of
// its two at later ones, the branch with the smaller reprojection error winning. Points nearly
// coplanar (the four eye corners and two nostrils of a flat face) use the coplanar variant,
// others the general one.
//
// POSIT's answer is then polished by Levenberg-Marquardt on the reprojection error (beyond the
// thesis; PositOptions::refine).
//
// The result is a Pose of Pose.h (Xc = F R X + t), whose head-to-camera matrix is the pose
// matrix T of Eq. 2-13.

#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "thead/geometry/Camera.h"
#include "thead/geometry/Pose.h"

namespace thead::core {

struct PositOptions {
  int maxIterations = 30;
  double convergence = 1e-10;  ///< stop when no epsilon (Eq. 2-8) changes by more than this
  /// Points are treated as coplanar when the smallest singular value of the object matrix is
  /// below this fraction of the largest.
  double coplanarRatio = 0.1;
  /// Beyond the thesis: polish POSIT's pose by Levenberg-Marquardt on the perspective
  /// reprojection error (OpenCV's solvePnPRefineLM), kept where it reprojects better.
  bool refine = true;
  bool isValid(std::string* why = nullptr) const;
};

struct PoseEstimate {
  Pose pose;
  double rmsErrorPx = 0;  ///< reprojection error of the points
  int iterations = 0;
  bool coplanar = false;  ///< which variant ran
  bool converged = false;
};

/// Estimates the pose from n >= 4 model points (head frame, mm; the first is the reference
/// M0) and their image points (pixels). Throws DataError for fewer than 4 points, mismatched
/// counts, or points that are all on a line.
PoseEstimate estimatePosePosit(const std::vector<glm::dvec3>& model, const std::vector<glm::dvec2>& image,
                               const CameraIntrinsics& camera, const PositOptions& options = {});

/// Projects head points with a pose (pixels).
std::vector<glm::dvec2> projectPoints(const std::vector<glm::dvec3>& model, const Pose& pose,
                                      const CameraIntrinsics& camera);

}  // namespace thead::core
