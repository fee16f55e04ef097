#include "AnalysisImage.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace thead::core::detail {

std::vector<Blob> blobs(const cv::Mat& mask, cv::Mat& labels, int minArea) {
  cv::Mat stats, cents;
  int n = cv::connectedComponentsWithStats(mask, labels, stats, cents, 8, CV_32S);
  std::vector<Blob> out;
  for (int i = 1; i < n; ++i) {
    Blob b;
    b.box = {stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP), stats.at<int>(i, cv::CC_STAT_WIDTH),
             stats.at<int>(i, cv::CC_STAT_HEIGHT)};
    b.area = stats.at<int>(i, cv::CC_STAT_AREA);
    b.centroid = {cents.at<double>(i, 0), cents.at<double>(i, 1)};
    b.label = i;
    if (b.area >= minArea) out.push_back(b);
  }
  return out;
}

std::pair<glm::dvec2, glm::dvec2> extremes(const cv::Mat& labels, const Blob& b) {
  auto column = [&](int x) {
    double sum = 0;
    int n = 0;
    for (int y = b.box.y; y < b.box.y + b.box.height; ++y)
      if (labels.at<int>(y, x) == b.label) sum += y, ++n;
    return n ? sum / n : b.centroid.y;
  };
  int x0 = b.box.x, x1 = b.box.x + b.box.width - 1;
  // Half a pixel beyond the last covered pixel centre: the contour passes between pixels.
  return {{x0 - 0.5, column(x0)}, {x1 + 0.5, column(x1)}};
}

double circularMean(const std::vector<double>& deg) {
  double sx = 0, sy = 0;
  for (double d : deg)
    sx += std::cos(d * 3.14159265358979323846 / 180), sy += std::sin(d * 3.14159265358979323846 / 180);
  double m = std::atan2(sy, sx) * 180 / 3.14159265358979323846;
  return m < 0 ? m + 360 : m;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

}  // namespace thead::core::detail
