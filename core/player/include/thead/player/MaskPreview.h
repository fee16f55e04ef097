#pragma once
// A part's mask seen as the 2.5D renderer uses it (the mask editor's right-hand picture and the
// figure `thead db masks --fit` reports): a sample drawn onto a recorded base frame through a
// given alpha, and the seam that makes.

#include <cmath>
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "thead/player/TalkingHead.h"

namespace thead::core {

struct MaskPreview {
  cv::Mat frame;      ///< the base frame with the sample drawn on it (8-bit BGR, the camera's size)
  double seam = NAN;  ///< seamGradient there: grey levels a pixel across the soft border
  cv::Rect region;    ///< where the part lands in the frame, with kMaskRegionMargin around it
};

/// Share of the part's size shown around it in MaskPreview::region.
inline constexpr double kMaskRegionMargin = 0.35;

/// The part's sample of sampleFrame drawn on baseFrame's recorded base face through alpha8
/// (8-bit, the part's view size), with the model's grain, as the 2.5D renderer draws a frame.
/// Throws DataError for a model without base-face crops, a part without an overlay or sample.
MaskPreview previewMask(const TalkingHead& head, const std::string& part, const cv::Mat& alpha8, int64_t sampleFrame,
                        int64_t baseFrame);

/// The mean seam of `samples` samples spread evenly over the kept frames, each drawn on the
/// model's first kept frame (a neutral face) through alpha8. NaN for a model without base-face
/// crops.
double meanMaskSeam(const TalkingHead& head, const std::string& part, const cv::Mat& alpha8, int samples = 20);

}  // namespace thead::core
