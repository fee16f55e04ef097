#pragma once
// The pose precision study of thesis Fig. 2.24: how errors of the feature points (pixels)
// become errors of the head pose (degrees, millimetres of depth), for POSIT and, in the same
// run on the same perturbed points, OpenCV's solvePnP (IPPE, SQPNP, ITERATIVE).
//
// Points: the four eye corners and two nostrils of the head model. Like the thesis, every
// point may be displaced by one of nine offsets (dx, dy in {-p, 0, p}); with six points that is
// 9^6 = 531441 combinations per perturbation p, all computed when `samples` is 0, or that many
// drawn at random.

#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "thead/geometry/Camera.h"
#include "thead/geometry/Pose.h"

namespace thead::core {

struct PoseStudyOptions {
  std::vector<double> perturbationsPx{0.5, 1.0, 1.5, 2.0};
  int samples = 20000;  ///< combinations per perturbation; 0 = all 9^6
  Pose truePose;        ///< default: the talent's rest pose, 5 degrees nod and turn
  CameraIntrinsics camera = CameraIntrinsics::talentDefault(640, 480);
  uint64_t seed = 1;
  bool withOpenCv = true;  ///< also run solvePnP
  /// Flatten the points onto their least-squares plane first: the coplanar case of the
  /// thesis (and the only one OpenCV's IPPE solves).
  bool coplanar = false;
  bool isValid(std::string* why = nullptr) const;
};

struct PoseStudyRow {
  std::string method;  ///< "posit" (the thesis), "posit+lm" (polished), "ippe", "sqpnp", "iterative"
  double perturbationPx = 0;
  int solved = 0;                            ///< poses computed (a method may refuse, e.g. IPPE for points off a plane)
  double meanAngleDeg = 0, maxAngleDeg = 0;  ///< largest of the three angle errors, mean and max
  double meanDepthMm = 0, maxDepthMm = 0;    ///< |tz error|
  double microsecondsPerPose = 0;
};

struct PoseStudy {
  std::vector<PoseStudyRow> rows;
  std::string table() const;  ///< one line per row, aligned
};

/// Runs the study with the six pose points of `points` (head frame, mm: four eye corners, two
/// nostrils). Throws DataError for invalid options.
PoseStudy runPoseStudy(const std::vector<glm::dvec3>& points, const PoseStudyOptions& options = {});

/// Draws mean angle error against perturbation, one line per method (PNG).
void writePoseStudyPlot(const PoseStudy& study, const std::string& path);

}  // namespace thead::core
