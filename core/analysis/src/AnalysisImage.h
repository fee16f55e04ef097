#pragma once
// Image helpers shared by the analysis's translation units (internal to core/analysis).

#include <utility>
#include <vector>

#include <glm/vec2.hpp>
#include <opencv2/core.hpp>

#include "thead/analysis/FaceAnalysis.h"

namespace thead::core::detail {

/// A connected region of a binary image.
struct Blob {
  cv::Rect box;
  int area = 0;
  glm::dvec2 centroid{0.0};
  int label = 0;
};

/// The connected regions (8-connected) of at least minArea pixels; labels receives the label image.
std::vector<Blob> blobs(const cv::Mat& mask, cv::Mat& labels, int minArea);

/// The leftmost and rightmost points of a blob: the extreme columns, at the mean row of the
/// blob's pixels in them.
std::pair<glm::dvec2, glm::dvec2> extremes(const cv::Mat& labels, const Blob& b);

/// The circular mean of angles in degrees, in [0, 360).
double circularMean(const std::vector<double>& deg);

/// The value at quantile q (nearest rank) of v; 0 for none.
double quantile(std::vector<double> v, double q);

/// The largest face OpenCV's cascade (model.faceCascade) finds in a grey frame, at least a third
/// of the frame's height; false when none or no cascade (FaceSources.cpp).
bool cascadeFace(const FaceModel& model, const cv::Mat& grey, cv::Rect& box);
/// The moving head's box by frame differencing (thesis §2.6.2) of two consecutive frames; false
/// when nothing moved enough (FaceSources.cpp).
bool motionBox(const cv::Mat& previousBgr, const cv::Mat& grey, cv::Rect& box);

}  // namespace thead::core::detail
