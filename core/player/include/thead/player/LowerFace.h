#pragma once
// The lower face measured as a viewer sees it (issue 25, goal 6): where the chin is, and whether
// the region a mouth sample covers is as light and as detailed as the face around it. Both on
// pose-normalized views of the mouth part (PartNormalizer), so that a synthesized frame, its
// recorded counterpart and a stored sample are measured alike.

#include <opencv2/core.hpp>

#include "thead/geometry/Camera.h"
#include "thead/geometry/Pose.h"
#include "thead/model/HeadModel.h"
#include "thead/samples/PartNormalizer.h"

namespace thead::core {

struct LowerFaceOptions {
  double marginMm = 8;         ///< the measuring view reaches this far beyond the mouth part
  double bandMm = 4;           ///< width of the bands inside and outside the mask's soft border
  double chinFromMm = 28;      ///< the chin is looked for from this far below the mouth centre ...
  double chinToMm = 75;        ///< ... to this far (or the view's bottom)
  double midlineHalfMm = 6;    ///< columns this close to the midline make the chin's profile
  double minChinStep = 4;      ///< grey levels per mm: a weaker bright-to-dark step is no chin
  double detailSigmaPx = 1.0;  ///< local contrast: mean |I - Gaussian(I, this sigma)|
  bool isValid(std::string* why = nullptr) const;
};

/// The chin on a normalized mouth view (8-bit BGR): the strongest bright-to-dark step going down
/// (the lit chin over the shadowed neck) in the midline's luminance profile between chinFromMm
/// and chinToMm below the mouth centre (head frame mm), sub-pixel. Returns mm below the mouth
/// centre, NaN when no step of minChinStep is there.
double measureChinMm(const cv::Mat& view, const PartView& geometry, glm::dvec2 mouthCentreMm,
                     const LowerFaceOptions& options = {});

/// Pixel-scale detail, the measure of LowerFaceMeter and of the grain's calibration: the mean
/// |I - Gaussian(I, sigmaPx)| of the luminance (8-bit grey) of an 8-bit BGR image over mask
/// (8-bit, non-zero = counted); NaN for an empty mask.
double pixelDetail(const cv::Mat& bgr, const cv::Mat& mask, double sigmaPx = 1.0);
/// Whether two pictures of the same scene hold the same fine texture: the correlation over mask
/// of their luminances' high-pass (I - Gaussian(I, sigmaPx)). 1: the same stubble and pores; near
/// 0 for a smoothed copy with noise added, however much detail the noise gives it. NaN over an
/// empty mask or a flat picture.
double detailCorrelation(const cv::Mat& bgrA, const cv::Mat& bgrB, const cv::Mat& mask, double sigmaPx = 1.0);

struct MaskBorderStats {
  double insideMean = NAN, outsideMean = NAN;      ///< luminance (0..255) just inside / outside
  double insideDetail = NAN, outsideDetail = NAN;  ///< local contrast (grey levels)
  double meanStep() const { return insideMean - outsideMean; }
  double detailRatio() const { return insideDetail / outsideDetail; }
};

/// Measures a face's lower part around a mouth mask: a view of a head's mouth part with a
/// margin around it, a model's mask carried into that view, a frame normalized into it at a pose.
/// With the generic head as the ruler (checkFinalVideo), models of any head and mask are
/// measured over the same stretch of face, each at its own mask's border.
/// The skin's sharpness (LowerFaceMeter::skinSharpness), grey levels a mm.
struct SkinSharpness {
  double inside = NAN;   ///< over the opaque mask but the lips: the sample's cheeks and chin
  double outside = NAN;  ///< over the view outside the mask: the base face around it
};

/// Mean colours (B, G, R, 0..255) of three regions of a lower-face view
/// (LowerFaceMeter::colours): what a viewer sees as a cast of the face or as lips pinker than
/// the face's.
struct FaceColours {
  cv::Vec3d lips{NAN, NAN, NAN};        ///< the reddest quarter of the lips' box (the lips)
  cv::Vec3d skinInside{NAN, NAN, NAN};  ///< the opaque mask but the lips' box (the sample's cheeks and chin)
  cv::Vec3d outside{NAN, NAN, NAN};     ///< the view outside the mask (the base face around it)
};

class LowerFaceMeter {
 public:
  /// ruler: the head whose mouth part (plus the margin) makes the view; mask: the model's mouth
  /// mask (8-bit, 255 opaque) in maskView, the view of the model's samples, whose resolution and
  /// mouth placement the meter takes. Throws DataError for invalid options or a head without a mouth.
  LowerFaceMeter(const HeadModel& ruler, const cv::Mat& mask, const PartView& maskView,
                 const LowerFaceOptions& options = {});
  const PartView& view() const { return normalizer_.view(); }
  /// The mask in view() (float, 0..1).
  const cv::Mat& alpha() const { return alpha_; }
  glm::dvec2 mouthCentreMm() const { return mouthCentre_; }

  /// The frame's mouth region normalized into view() at the pose.
  cv::Mat normalize(const cv::Mat& frame, const Pose& pose, const CameraIntrinsics& camera) const;
  /// Luminance and detail in the bands just inside (alpha >= 0.98) and just outside (alpha = 0)
  /// the mask's soft border, on a view from normalize().
  MaskBorderStats border(const cv::Mat& view) const;
  /// measureChinMm on a view from normalize().
  double chinMm(const cv::Mat& view) const;
  /// The sharpness of the lips as an eye sees it: the 97th percentile of the luminance's
  /// gradient (grey levels a mm, Sobel) after a Gaussian of 0.6 px -- the lip and teeth edges,
  /// which blur lowers and the renderer's grain does not raise -- over the lips (26 mm either
  /// side of the mouth centre, 12 mm above and below). NaN when that box is off the view.
  double lipSharpness(const cv::Mat& view) const;
  /// The skin's sharpness: the 90th percentile of the same gradient over the cheeks and chin
  /// (the opaque mask but the lips' box) and over the face outside the mask (folds, the chin's
  /// outline, stubble: what a softer synthesis loses first). NaN where a region is off the view.
  SkinSharpness skinSharpness(const cv::Mat& view) const;
  /// The mean colours of the lips, the skin inside the mask and the face outside it, on a view
  /// from normalize(). The lips are the quarter of the lips' box reddest by (R - G) / R, so an
  /// open mouth's dark and the skin around the lips stay out. NaN where a region is off the view.
  FaceColours colours(const cv::Mat& view) const;

 private:
  LowerFaceOptions options_;
  PartNormalizer normalizer_;
  /// The lips' box (lipSharpness) in view(), clipped to it.
  cv::Rect lipBox() const;

  cv::Mat alpha_, inside_, outside_, skinInside_, skinOutside_;
  cv::Mat lipMask_;  // 255 over lipBox(); empty when the box is too small to measure
  glm::dvec2 mouthCentre_{0.0};
};

}  // namespace thead::core
