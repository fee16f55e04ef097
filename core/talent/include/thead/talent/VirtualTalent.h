#pragma once
// The virtual talent: the generic head model painted (skin, lips of their own colour, a dark
// mouth cavity with teeth, eye whites and irises, brows, nostrils, hair), deformed by a face
// state (lips and jaw, lids, gaze), posed by the head articulation of Fig. 3.19, rendered through
// the project's renderer with shading and camera noise, and measured exactly: its ground truth
// (pose, every landmark in the image, mouth width and height in pixels and millimetres) is
// what image analysis should find.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "thead/analysis/FaceTrack.h"
#include "thead/geometry/Camera.h"
#include "thead/geometry/Pose.h"
#include "thead/model/GenericHead.h"
#include "thead/model/HeadModel.h"
#include "thead/render/Renderer.h"
#include "thead/talent/FaceState.h"

namespace thead::core {

struct TalentAppearance {
  uint64_t seed = 1;               ///< skin blotches
  cv::Scalar skin{128, 156, 205};  ///< BGR
  cv::Scalar lips{92, 86, 172};
  cv::Scalar hair{38, 48, 62};
  cv::Scalar brows{40, 50, 66};
  cv::Scalar iris{45, 80, 115};
  cv::Scalar background{150, 112, 62};  ///< a studio blue, as in GRID
  double noiseSigma = 2.0;              ///< camera noise, grey levels (0: none)
};

/// A deformed, posed face: the parts in head coordinates after the face state moved them.
struct PosedFace {
  std::vector<HeadPart> parts;  ///< same order as the model's
  Pose pose;
};

class VirtualTalent {
 public:
  /// The model must be the generic model built from `shape` (or read from its files).
  /// restMm: camera-frame position of the head origin in the rest pose.
  VirtualTalent(HeadModel model, GenericHeadShape shape, TalentAppearance appearance, CameraIntrinsics camera,
                glm::dvec3 restMm = {0, -30, 800});

  const HeadModel& model() const { return model_; }
  const CameraIntrinsics& camera() const { return camera_; }
  const std::map<std::string, cv::Mat>& textures() const { return textures_; }

  /// Deforms the parts (lips, jaw, lids, globes, lower teeth) and computes the pose.
  PosedFace pose(const FaceState& state) const;

  /// Renders a face state. noiseSeed picks the camera noise (same seed, same picture).
  cv::Mat render(Renderer& renderer, const FaceState& state, uint64_t noiseSeed) const;

  /// The exact measurements of a face state: pose, mouth, lids, and every landmark projected
  /// (FaceFrame::points in the order of pointNames()).
  FaceFrame truth(const FaceState& state) const;
  /// The names of the points in FaceFrame::points: every landmark of the model.
  const std::vector<std::string>& pointNames() const { return pointNames_; }

 private:
  HeadModel model_;
  GenericHeadShape shape_;
  TalentAppearance look_;
  CameraIntrinsics camera_;
  glm::dvec3 rest_;
  std::map<std::string, cv::Mat> textures_;
  RenderMesh baseMesh_;
  std::vector<std::string> pointNames_;
  std::vector<int16_t> noise_;
};

}  // namespace thead::core
