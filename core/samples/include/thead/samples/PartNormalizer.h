#pragma once
// Sample extraction and normalization (thesis §2.6.4, Fig. 2.27): a facial part seen under any
// head pose is re-projected into its frontal, normalized view, so that all samples of the part
// are aligned and of one size and the pose is factored out.
//
// The normalized view of a part is the frontal orthographic view of its 3D shape: pixel (u, v)
// shows the head-frame point whose x, y are view().toMm(u + 0.5, v + 0.5) and whose z is the
// part's surface there (the part's quads rasterized once; over the opening of the lips or lids,
// the surface spanned across the hole). For a frame, each such 3D point is projected with the
// frame's pose and camera and the image is sampled there bilinearly. This is the thesis's
// quad-to-quad bilinear mapping done exactly: every pixel goes through the 3D surface, so the
// perspective inside each quad is right too.

#include <optional>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <opencv2/core.hpp>

#include "thead/geometry/Camera.h"
#include "thead/geometry/Pose.h"
#include "thead/model/HeadModel.h"

namespace thead::core {

/// The pixel grid of a part's normalized view.
struct PartView {
  std::string part;
  int width = 0, height = 0;  ///< pixels (both even, for 4:2:0 codecs)
  double pxPerMm = 1;         ///< resolution
  glm::dvec2 originMm{0.0};   ///< head-frame x, y of the top-left corner of pixel (0, 0)
  glm::dvec2 offsetMm{0.0};   ///< shift of the part from the generic model (a talent's mouth placement)

  /// Sample pixel coordinates (continuous; pixel centres at +0.5) of a head-frame x, y.
  glm::dvec2 toPixel(glm::dvec2 xyMm) const {
    return {(xyMm.x - originMm.x) * pxPerMm, (originMm.y - xyMm.y) * pxPerMm};
  }
  /// Head-frame x, y of sample pixel coordinates.
  glm::dvec2 toMm(glm::dvec2 px) const { return {originMm.x + px.x / pxPerMm, originMm.y - px.y / pxPerMm}; }
};

/// How a normalized sample is resampled from its frame. Bilinear interpolation at about one
/// frame pixel a sample pixel, with the fractional offsets a pose gives, halves the finest detail
/// (a half-pixel shift is a [1/2 1/2] filter); bicubic keeps it (docs/player.md, "The samples'
/// resampling").
enum class Resampling { Linear, Cubic, Lanczos };

const char* resamplingName(Resampling r);
/// "linear", "cubic" or "lanczos"; nullopt for anything else.
std::optional<Resampling> parseResampling(const std::string& name);

class PartNormalizer {
 public:
  /// Builds the view of a part of the model at pxPerMm pixels per millimetre, the part shifted
  /// by offsetMm in x, y, with marginMm around the part's bounds. Throws DataError if the model
  /// has no such part.
  PartNormalizer(const HeadModel& model, const std::string& part, double pxPerMm, glm::dvec2 offsetMm = glm::dvec2(0.0),
                 double marginMm = 0.0);

  const PartView& view() const { return view_; }
  /// The head-frame 3D point behind a pixel centre.
  const glm::dvec3& surfacePoint(int u, int v) const { return points_[static_cast<size_t>(v) * view_.width + u]; }
  /// 255 where the pixel lies on one of the part's polygons, 0 over its opening or outside.
  const cv::Mat& coverage() const { return coverage_; }

  /// The normalized sample of the part in a frame (8-bit, any channel count) under a pose:
  /// view().width x view().height, same type as the frame. Points projecting outside the
  /// frame take the nearest border pixel. Resampled bilinearly unless told otherwise (the
  /// measures that compare frames; the model's samples are bicubic, BuildModelOptions).
  cv::Mat normalize(const cv::Mat& frame, const Pose& pose, const CameraIntrinsics& camera,
                    Resampling resampling = Resampling::Linear) const;
  /// Where each pixel of the view falls in the frame (the remap of normalize()): CV_32FC2.
  cv::Mat sourceMap(const Pose& pose, const CameraIntrinsics& camera) const;

 private:
  PartView view_;
  std::vector<glm::dvec3> points_;
  cv::Mat coverage_;
};

/// The resolution that keeps about the pixel count of the part in the frames (§2.6.4): the
/// median over the given depths (camera-frame z of the part, mm) of fx / depth.
double matchedResolution(const CameraIntrinsics& camera, std::vector<double> depthsMm);

}  // namespace thead::core
