#pragma once
// The recorded scene behind the 3D renderer's head (issue 28, "the 3D renderer on a real
// talent"): one recorded frame as the 2.5D renderer draws it (the model's backdrop, the frame's
// base-face crop pasted: hair, ears, neck, shoulders), its head region moved with the head. The
// 3D head is drawn over a key colour, and composite() lays it on the moved scene through its
// coverage, feathered, so the face's outline is soft and the hair and neck around it are the
// talent's own.
//
// The motion: the 2D affine transform that best carries the base part's outline (the vertices on
// the convex hull of its projection at the recorded frame's pose) to its projection at the
// frame's articulated pose, applied in full above the chin and around the head, fading to none
// where the neck meets the shoulders (the head's neck-base landmark; the neck stretches), beside
// and well above the head and at the frame's edges (the backdrop stays): a displacement field,
// so nothing is seen twice.

#include <vector>

#include <glm/vec3.hpp>
#include <opencv2/core.hpp>

#include "thead/geometry/Camera.h"
#include "thead/geometry/Pose.h"
#include "thead/model/HeadModel.h"

namespace thead::core {

class RecordedScene {
 public:
  /// The colour (BGR) the 3D head is drawn over: composite() takes what shows it as uncovered.
  static cv::Scalar key() { return cv::Scalar(255, 0, 255); }

  /// scene: the recorded frame as drawn (8-bit BGR, the camera's size); recordedPose: its head
  /// pose; head: the talent's head model (its base part). Throws DataError for a scene of
  /// another size than the camera's or a head without a base part.
  RecordedScene(cv::Mat scene, const Pose& recordedPose, const HeadModel& head, const CameraIntrinsics& camera);

  /// The scene with its head region moved from the recorded pose to `pose`.
  cv::Mat at(const Pose& pose) const;
  /// rendered (over key()) laid on at(pose) through its coverage: the covered pixels shrunk by
  /// 3 px and blurred by kFeatherPx, so the outline blends over its last 3-4 px and none of the
  /// key shows.
  /// headWeight, when given: the rendered head's weight at each pixel (float 0..1).
  cv::Mat composite(const cv::Mat& rendered, const Pose& pose, cv::Mat* headWeight = nullptr) const;
  /// The weight of the motion at each pixel (float, 1: moves with the head, 0: stays).
  const cv::Mat& motionWeight() const { return weight_; }

  static constexpr double kFeatherPx = 1.2;  ///< sd of the outline's blur, pixels

 private:
  cv::Mat scene_;
  Pose recordedPose_;
  CameraIntrinsics camera_;
  std::vector<glm::dvec3> anchors_;           // the base part's outline vertices, head frame mm
  std::vector<cv::Point2d> anchorsRecorded_;  // ... projected at the recorded pose, pixels
  cv::Mat weight_;                            // CV_32F, the camera's size
};

}  // namespace thead::core
