#include "thead/render/ColourScale.h"

#include <algorithm>
#include <cmath>

namespace thead::core {

cv::Vec3b colourScaleBgr(double t) {
  t = std::clamp(t, 0.0, 1.0);
  const double r = std::clamp(2 * t - 0.5, 0.0, 1.0) * 255, g = (1 - std::abs(2 * t - 1)) * 255,
               b = std::clamp(1.5 - 2 * t, 0.0, 1.0) * 255;
  return cv::Vec3b(uchar(b), uchar(g), uchar(r));
}

cv::Mat colourScaleTexture(bool withAlpha, uchar alpha) {
  cv::Mat t(1, 256, withAlpha ? CV_8UC4 : CV_8UC3);
  for (int i = 0; i < 256; ++i) {
    const cv::Vec3b c = i < 255 ? colourScaleBgr(i / 254.0) : cv::Vec3b(115, 115, 115);
    if (withAlpha)
      t.at<cv::Vec4b>(0, i) = cv::Vec4b(c[0], c[1], c[2], alpha);
    else
      t.at<cv::Vec3b>(0, i) = c;
  }
  return t;
}

glm::vec2 colourScaleTexcoord(double value, double fullScale) {
  if (value < 0 || !(fullScale > 0)) return {255.5f / 256.0f, 0.5f};
  return {float(std::min(value / fullScale, 1.0) * 254.0 + 0.5) / 256.0f, 0.5f};
}

}  // namespace thead::core
