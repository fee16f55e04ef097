#pragma once
// A facial part's alpha mask (thesis §2.3.3, Eq. 2-2) in the pixels of its normalized view.

#include <opencv2/core.hpp>

#include "thead/model/MaskContours.h"
#include "thead/samples/PartNormalizer.h"

namespace thead::core {

/// The mask of Eq. 2-2 (over the contours' curves, PartContours::smooth): 1 inside the inner contour, 0 outside the
/// outer one, and in between dist(OC, p) / (dist(OC, p) + dist(IC, p)). CV_32F of view.width x view.height, values in
/// [0, 1], evaluated at pixel centres.
cv::Mat alphaMask(const PartContours& contours, const PartView& view);

/// The mask as an 8-bit grey image (0..255), for files and editors.
cv::Mat alphaMask8(const cv::Mat& alpha);

}  // namespace thead::core
