#pragma once
// The shape/texture analysis of thesis §2.6.2 (Eq. 2-3, Fig. 2.17-2.19): eyes, brows, nostrils
// and the mouth are dark, horizontally elongated elements. The luminance minus its running
// average over an averaging window (a high-pass), convolved with a rectangular structuring
// kernel of the elements' size, is thresholded where the number of runs (run-length encoding,
// row by row) is largest, plus an offset; connected components of the result are candidate
// facial elements, independent of colour.
//
// The five parameters (averaging window awx x awy, kernel kx x ky, threshold offset) are tuned
// on the marked training frames: a frame scores 100 when every marked element (the two eyes,
// the two nostrils, the mouth) has a component of about its size at its place; each parameter
// is scanned in turn with the others fixed (Fig. 2.18 scans kx, Fig. 2.19 the offset).

#include <string>
#include <utility>
#include <vector>

#include <glm/vec2.hpp>
#include <opencv2/core.hpp>

namespace thead::core {

struct ShapeFilterParams {
  int averageW = 15, averageH = 9;  ///< running-average window (pixels)
  int kernelW = 7, kernelH = 3;     ///< structuring kernel (pixels)
  /// Added to the threshold of Eq. 2-3, in units of the filtered image's standard deviation
  /// (positive: only the darker elements).
  double offset = 0.0;
  bool isValid(std::string* why = nullptr) const;
  /// Defaults scaled to a face whose inner eye corners are eyeDistancePx apart.
  static ShapeFilterParams forEyeDistance(double eyeDistancePx);
};

/// The filtered image (32-bit float, larger = darker element) of an 8-bit BGR or grey image.
cv::Mat shapeResponse(const cv::Mat& image, const ShapeFilterParams& params);

/// The threshold of Eq. 2-3 over a response image: the one that gives the most runs of
/// above-threshold pixels along the rows of `region` (the whole image if empty).
double maxRunsThreshold(const cv::Mat& response, const cv::Rect& region = {});

/// The binary image (255 = element) of Eq. 2-3 with the params' offset, within region (the
/// rest 0).
cv::Mat shapeFilter(const cv::Mat& image, const ShapeFilterParams& params, const cv::Rect& region = {});

/// One marked facial element: where a component should be, and its width (pixels).
struct MarkedElement {
  std::string name;  ///< "eye-left", "eye-right", "nostril-left", "nostril-right", "mouth"
  cv::Point2d centre;
  double width = 0;
};
/// The elements of a marked frame's points (eye corners, nostrils, mouth corners); the
/// nostrils' width is a fifth of the inner eye-corner distance. Elements whose points are not
/// all marked are left out.
std::vector<MarkedElement> markedElements(const std::vector<std::pair<std::string, glm::dvec2>>& points);

/// The thesis's quality measure: 100 x the share of elements with a component whose centre is
/// within a third of the element's width (at least 2 px) of its place and whose width is 0.5 to
/// 1.6 of it.
double shapeFilterScore(const cv::Mat& binary, const std::vector<MarkedElement>& elements);

struct ShapeScan {
  ShapeFilterParams best;
  double bestScore = 0;  ///< mean score over the frames, 0..100
  /// The last round's scans of kx (Fig. 2.18) and of the offset (Fig. 2.19): value, score.
  std::vector<std::pair<double, double>> kernelWScan, offsetScan;
};

/// Tunes the five parameters on frames (8-bit BGR) with their marked points: each parameter
/// scanned in turn over its range (windows 0.3..2.5 d, kernels 0.04..1 d, offsets -1..2.5),
/// the best kept, two rounds, from two starts (forEyeDistance(d), and the same with a kernel
/// small enough to part the nostrils); the better result is kept. Scored within the box of the
/// elements grown by d. Throws DataError without a frame whose elements are all marked.
ShapeScan tuneShapeFilter(const std::vector<cv::Mat>& frames,
                          const std::vector<std::vector<std::pair<std::string, glm::dvec2>>>& points,
                          double eyeDistancePx);

/// Fig. 2.18 and Fig. 2.19 as PNG: the quality measure against kx and against the offset.
void writeShapeScanPlots(const ShapeScan& scan, const std::string& kernelPng, const std::string& offsetPng);

}  // namespace thead::core
