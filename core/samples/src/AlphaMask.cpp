#include "thead/samples/AlphaMask.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

namespace thead::core {

cv::Mat alphaMask(const PartContours& contours, const PartView& view) {
  auto toPx = [&](const std::vector<glm::dvec2>& poly) {
    std::vector<cv::Point2f> out;
    for (const auto& p : poly) {
      glm::dvec2 q = view.toPixel(p);
      out.emplace_back(static_cast<float>(q.x), static_cast<float>(q.y));
    }
    return out;
  };
  const std::vector<cv::Point2f> ic = toPx(contours.innerCurve()), oc = toPx(contours.outerCurve());
  cv::Mat a(view.height, view.width, CV_32F);
  for (int y = 0; y < view.height; ++y)
    for (int x = 0; x < view.width; ++x) {
      const cv::Point2f p(x + 0.5f, y + 0.5f);
      const double dIc = cv::pointPolygonTest(ic, p, true);  // > 0 inside
      float v = 0;
      if (dIc >= 0) {
        v = 1;
      } else {
        const double dOc = cv::pointPolygonTest(oc, p, true);
        if (dOc > 0) v = static_cast<float>(dOc / (dOc - dIc));
      }
      a.at<float>(y, x) = v;
    }
  return a;
}

cv::Mat alphaMask8(const cv::Mat& alpha) {
  cv::Mat out;
  alpha.convertTo(out, CV_8U, 255.0);
  return out;
}

}  // namespace thead::core
