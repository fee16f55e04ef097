// The colour classes of the analysis (thesis §2.6.2, Eq. 2-4): HSL boxes learnt from samples.
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <map>
#include <mutex>
#include <numeric>
#include <set>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "AnalysisImage.h"
#include "thead/analysis/FaceAnalysis.h"
#include "thead/analysis/Posit.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/media/VideoReader.h"
#include "thead/session/Session.h"

namespace thead::core {

using detail::circularMean;
using detail::quantile;

Hsl toHsl(const cv::Vec3b& bgr) {
  const double b = bgr[0] / 255.0, g = bgr[1] / 255.0, r = bgr[2] / 255.0;
  const double mx = std::max({r, g, b}), mn = std::min({r, g, b});
  Hsl c;
  c.l = (mx + mn) / 2;
  if (mx - mn < 1e-12) return c;  // grey: hue undefined (0), saturation 0
  c.s = (mx - mn) / (mx + mn > 1 ? 2 - mx - mn : mx + mn);
  const double d = mx - mn;
  double h;
  if (mx == r)
    h = 60 * std::fmod((g - b) / d, 6.0);
  else if (mx == g)
    h = 60 * ((b - r) / d + 2);
  else
    h = 60 * ((r - g) / d + 4);
  c.h = h < 0 ? h + 360 : h;
  return c;
}

bool HslBox::contains(const Hsl& c) const {
  bool hue = hueLo <= hueHi ? (c.h >= hueLo && c.h <= hueHi) : (c.h >= hueLo || c.h <= hueHi);
  return hue && c.s >= satLo && c.s <= satHi && c.l >= lumLo && c.l <= lumHi;
}

bool ColourClass::contains(const cv::Vec3b& bgr) const {
  Hsl c = toHsl(bgr);
  return std::any_of(boxes.begin(), boxes.end(), [&](const HslBox& b) { return b.contains(c); });
}

ColourClass ColourClass::learn(const std::string& name, const std::vector<cv::Vec3b>& samples, double margin) {
  if (samples.size() < 5)
    throw DataError("too few colour samples for \"" + name + "\" (" + std::to_string(samples.size()) + "; 5 or more)");
  std::vector<double> h, s, l;
  for (const auto& p : samples) {
    Hsl c = toHsl(p);
    h.push_back(c.h), s.push_back(c.s), l.push_back(c.l);
  }
  double mean = circularMean(h);
  std::vector<double> dh;  // hue around its mean, in (-180, 180]
  for (double v : h) {
    double d = std::fmod(v - mean + 540.0, 360.0) - 180.0;
    dh.push_back(d);
  }
  HslBox b;
  // Hue gets a fixed margin of 6 degrees: skin and lips differ by little more than 20.
  double lo = quantile(dh, 0.04) - 6, hi = quantile(dh, 0.96) + 6;
  b.hueLo = std::fmod(mean + lo + 720, 360.0);
  b.hueHi = std::fmod(mean + hi + 720, 360.0);
  if (hi - lo >= 360) b.hueLo = 0, b.hueHi = 360;
  b.satLo = std::max(0.0, quantile(s, 0.02) - margin);
  b.satHi = std::min(1.0, quantile(s, 0.98) + margin);
  b.lumLo = std::max(0.0, quantile(l, 0.02) - margin);
  b.lumHi = std::min(1.0, quantile(l, 0.98) + margin);
  ColourClass out;
  out.name = name;
  out.boxes = {b};
  return out;
}

cv::Mat ColourClass::mask(const cv::Mat& bgr) const {
  cv::Mat m;
  mask(bgr, m);
  return m;
}

void ColourClass::mask(const cv::Mat& bgr, cv::Mat& m) const {
  THEAD_ASSERT(bgr.type() == CV_8UC3, "colour masks are of 8-bit BGR images");
  std::call_once(table_->once, [this] {
    table_->lut.resize(size_t{1} << 24);
    for (uint32_t c = 0; c < (1u << 24); ++c)
      table_->lut[c] = contains(cv::Vec3b(static_cast<uchar>(c & 255), static_cast<uchar>((c >> 8) & 255),
                                          static_cast<uchar>(c >> 16)))
                           ? 255
                           : 0;
  });
  const uint8_t* lut = table_->lut.data();
  m.create(bgr.size(), CV_8U);
  for (int y = 0; y < bgr.rows; ++y) {
    const uchar* row = bgr.ptr<uchar>(y);
    uchar* out = m.ptr<uchar>(y);
    for (int x = 0; x < bgr.cols; ++x, row += 3) out[x] = lut[row[0] | (row[1] << 8) | (row[2] << 16)];
  }
}

}  // namespace thead::core
