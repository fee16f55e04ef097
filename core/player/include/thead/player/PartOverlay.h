#pragma once
// Drawing a normalized facial-part sample back onto a face (thesis §2.3.3, Eq. 2-1): the inverse
// of PartNormalizer::normalize. The part's view is a grid of pixel centres, each a point of the
// part's 3D surface (head frame, mm); under a pose those points project into the frame, and
// every frame pixel inside the projected grid reads the sample where it came from (bilinear)
// and blends it through the part's alpha mask: D' = a S + (1 - a) D.

#include <string>

#include <opencv2/core.hpp>

#include "thead/geometry/Camera.h"
#include "thead/geometry/Pose.h"
#include "thead/render/Renderer.h"
#include "thead/samples/PartNormalizer.h"

namespace thead::core {

/// How PartOverlay::draw joins a sample to the face under it.
struct OverlayBlend {
  /// Match the sample's colour to the frame's over the mask's soft border (alpha 0.1..0.9): its
  /// luminance scaled (0.5..2) and its chroma shifted so that the means there agree. Samples
  /// recorded under other light then join the face without an edge or a cast. Beyond the thesis,
  /// which relies on even studio light. Default on.
  bool matchColour = true;
  /// Grain, as compositors regrain an inserted plate and as AV1's film-grain synthesis restores
  /// what the encoder removed: luminance noise (grainNoise) of this standard deviation (grey
  /// levels) added to the sample where it is drawn. The model's figure for the part (what the sample's
  /// compression and resampling took of the recording's pixel-scale detail) goes here; 0: none.
  double grainSd = 0;
  uint64_t grainSeed = 0;  ///< the noise of one frame (the same seed, the same picture)
  /// Unsharp mask on the drawn sample (amount; Gaussian of 1 px), except on pixels darker than
  /// 0.8 of the skin of the mask's soft border (the line between the lips, the cavity), which
  /// sharpened read as a gap: gives back the edges the sample's two resamplings, its compression
  /// and the junctions' blends soften. 0: none (default); the 2.5D renderer draws mouths with
  /// TalkingHead::sharpen.
  double sharpen = 0;
};

/// The 2.5D renderer's unsharp amount for mouth samples resampled bilinearly (models built
/// before bicubic samples): what brings their lips to the recording's sharpness on GRID s1.
inline constexpr double kMouthSharpen = 0.9;
/// The same for bicubic (or Lanczos) samples, which lose less in their normalization.
inline constexpr double kMouthSharpenCubic = 0.5;
/// OverlayBlend::sharpen as the 2.5D renderer draws a part of a model whose samples were
/// resampled so: kMouthSharpen or kMouthSharpenCubic for the mouth, else 0. The renderer, the
/// grain calibration and the mask editor's preview all draw with it (TalkingHead::sharpen).
double partSharpen(const std::string& part, Resampling resampling);

class PartOverlay {
 public:
  /// normalizer: the part's view as the model built it; alpha: the part's mask (8-bit, view
  /// size, 255 opaque). step: grid spacing in sample pixels (cells are drawn as two flat
  /// triangles; 2 keeps the mapping within a hundredth of a pixel of exact at these sizes).
  /// Throws DataError if the mask's size is not the view's.
  PartOverlay(const PartNormalizer& normalizer, cv::Mat alpha, int step = 2);

  const PartView& view() const { return view_; }
  const cv::Mat& alpha() const { return alpha_; }

  /// Blends sample (8-bit BGR, view size) into frame (8-bit BGR) under the pose, its colour and
  /// grain matched to the face as `blend` says.
  void draw(cv::Mat& frame, const cv::Mat& sample, const Pose& pose, const CameraIntrinsics& camera,
            const OverlayBlend& blend = {}) const;

  /// Where the part lands in a frame of `size` under the pose: its alpha there (8-bit grey, 255
  /// opaque), drawn as draw() draws a white sample.
  cv::Mat frameAlpha(cv::Size size, const Pose& pose, const CameraIntrinsics& camera) const;

  /// The grid as a mesh for the project's renderer (texture = the sample with the mask as its
  /// alpha, see withAlpha), in head coordinates.
  const RenderMesh& mesh() const { return mesh_; }
  /// The sample as BGRA with the mask as alpha, for mesh().
  cv::Mat withAlpha(const cv::Mat& sample) const;
  /// The sample with its colour matched (as OverlayBlend::matchColour) to reference's over the
  /// mask's soft border (reference: the face under the part, normalized into the view).
  cv::Mat matchColour(const cv::Mat& sample, const cv::Mat& reference) const;
  const PartNormalizer& normalizer() const { return normalizer_; }

 private:
  PartNormalizer normalizer_;
  PartView view_;
  cv::Mat alpha_;
  int cols_ = 0, rows_ = 0;         // grid size
  std::vector<glm::dvec3> points_;  // grid points, head frame
  std::vector<glm::vec2> uv_;       // their sample pixel coordinates (pixel centres at integers)
  RenderMesh mesh_;
};

/// The seam a mask makes where it joins a sample to the face (the mask editor's figure): the mean
/// grey-level gradient (Sobel, grey levels a pixel) of frame over the pixels the overlay's alpha
/// covers softly (0.1..0.9) under the pose. Lower: a smoother join. NaN when no such pixel is in
/// the frame.
double seamGradient(const cv::Mat& frame, const PartOverlay& overlay, const Pose& pose, const CameraIntrinsics& camera);

/// The renderer's grain: Gaussian noise of standard deviation sd (grey levels; float image of
/// size), blurred over 0.7 px as a recording's grain is; the same for the same seed.
cv::Mat grainNoise(cv::Size size, double sd, uint64_t seed);
/// bgr (8-bit BGR) with grainNoise(size, sd, seed) added to each channel alike (luminance grain).
cv::Mat withGrain(const cv::Mat& bgr, double sd, uint64_t seed);

/// Pastes a crop (8-bit BGR) into frame at origin, its border feathered over `feather` pixels
/// (alpha rising linearly from the crop's edge), so a recorded head crop joins the backdrop
/// without a hard edge.
void pasteFeathered(cv::Mat& frame, const cv::Mat& crop, cv::Point origin, int feather);

}  // namespace thead::core
