#include "thead/player/LowerFace.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "thead/base/Error.h"
#include "thead/model/HeadModel.h"

namespace thead::core {

bool LowerFaceOptions::isValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(marginMm >= 0) || !(bandMm > 0)) return fail("lower face: the margin must be >= 0 and the band > 0 mm");
  if (!(chinFromMm >= 0) || !(chinToMm > chinFromMm)) return fail("lower face: the chin range must be increasing");
  if (!(midlineHalfMm > 0) || !(detailSigmaPx > 0)) return fail("lower face: the midline and sigma must be > 0");
  return true;
}

namespace {

cv::Mat luminance(const cv::Mat& bgr) {
  THEAD_ASSERT(bgr.type() == CV_8UC3, "8-bit BGR views");
  cv::Mat g, f;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  g.convertTo(f, CV_32F);
  return f;
}

/// |I - Gaussian(I, sigma)| of a luminance image.
cv::Mat detailMap(const cv::Mat& lum, double sigmaPx) {
  cv::Mat blur, detail;
  cv::GaussianBlur(lum, blur, cv::Size(), sigmaPx);
  cv::absdiff(lum, blur, detail);
  return detail;
}

}  // namespace

double pixelDetail(const cv::Mat& bgr, const cv::Mat& mask, double sigmaPx) {
  if (cv::countNonZero(mask) == 0) return NAN;
  return cv::mean(detailMap(luminance(bgr), sigmaPx), mask)[0];
}

double measureChinMm(const cv::Mat& view, const PartView& geometry, glm::dvec2 mouthCentreMm,
                     const LowerFaceOptions& o) {
  const cv::Mat lum = luminance(view);
  const glm::dvec2 c = geometry.toPixel(mouthCentreMm);
  const int x0 = std::max(0, static_cast<int>(std::floor(c.x - o.midlineHalfMm * geometry.pxPerMm)));
  const int x1 = std::min(lum.cols - 1, static_cast<int>(std::ceil(c.x + o.midlineHalfMm * geometry.pxPerMm)));
  if (x0 > x1) return NAN;
  std::vector<double> profile(lum.rows, 0.0);
  for (int y = 0; y < lum.rows; ++y) {
    const float* r = lum.ptr<float>(y);
    for (int x = x0; x <= x1; ++x) profile[y] += r[x];
    profile[y] /= x1 - x0 + 1;
  }
  // Row y's centre lies (y + 0.5 - c.y) / pxPerMm mm below the mouth centre.
  const int yFrom = std::max(1, static_cast<int>(std::ceil(c.y + o.chinFromMm * geometry.pxPerMm - 0.5)));
  const int yTo = std::min(lum.rows - 2, static_cast<int>(std::floor(c.y + o.chinToMm * geometry.pxPerMm - 0.5)));
  int best = -1;
  double bestSlope = 0;
  for (int y = yFrom; y <= yTo; ++y) {
    const double slope = 0.5 * (profile[y + 1] - profile[y - 1]);  // grey levels per pixel, down
    if (slope < bestSlope) bestSlope = slope, best = y;
  }
  // At the range's end the step may go on beyond it: not located.
  if (best < 0 || best == yTo || -bestSlope * geometry.pxPerMm < o.minChinStep) return NAN;
  double sub = 0;
  if (best > yFrom && best < yTo) {
    const double a = 0.5 * (profile[best] - profile[best - 2]), b = bestSlope,
                 d = 0.5 * (profile[best + 2] - profile[best]);
    const double den = a - 2 * b + d;
    if (den > 1e-9) sub = std::clamp(0.5 * (a - d) / den, -0.5, 0.5);
  }
  return (best + 0.5 + sub - c.y) / geometry.pxPerMm;
}

LowerFaceMeter::LowerFaceMeter(const HeadModel& ruler, const cv::Mat& mask, const PartView& maskView,
                               const LowerFaceOptions& o)
    : options_(o), normalizer_(ruler, parts::kMouth, maskView.pxPerMm, maskView.offsetMm, o.marginMm) {
  std::string why;
  if (!o.isValid(&why)) throw DataError(why);
  THEAD_ASSERT(mask.type() == CV_8U && mask.cols == maskView.width && mask.rows == maskView.height,
               "an 8-bit mask of its view's size");
  const PartView& big = normalizer_.view();
  // The mask carried into this view: the same resolution, so a translation (pixel p of this
  // view is pixel p + shift of the mask's).
  const glm::dvec2 shift = maskView.toPixel(big.toMm({0.0, 0.0}));
  cv::Mat a;
  mask.convertTo(a, CV_32F, 1.0 / 255);
  const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, shift.x, 0, 1, shift.y);
  cv::warpAffine(a, alpha_, m, cv::Size(big.width, big.height), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_CONSTANT, cv::Scalar(0));
  // Bands: within bandMm of the soft border, on either side.
  const double band = o.bandMm * big.pxPerMm;
  cv::Mat opaque = alpha_ >= 0.98f, clear = alpha_ <= 0.005f, dIn, dOut;
  cv::distanceTransform(opaque, dIn, cv::DIST_L2, 3);
  cv::distanceTransform(clear, dOut, cv::DIST_L2, 3);
  inside_ = opaque & (dIn <= band);
  outside_ = clear & (dOut <= band);
  mouthCentre_ = 0.5 * (glm::dvec2(ruler.landmarkPosition(landmarks::kMouthLeft)) +
                        glm::dvec2(ruler.landmarkPosition(landmarks::kMouthRight))) +
                 maskView.offsetMm;
}

cv::Mat LowerFaceMeter::normalize(const cv::Mat& frame, const Pose& pose, const CameraIntrinsics& camera) const {
  return normalizer_.normalize(frame, pose, camera);
}

MaskBorderStats LowerFaceMeter::border(const cv::Mat& view) const {
  const cv::Mat lum = luminance(view);
  THEAD_ASSERT(lum.size() == alpha_.size(), "a view from LowerFaceMeter::normalize");
  const cv::Mat detail = detailMap(lum, options_.detailSigmaPx);
  MaskBorderStats s;
  if (cv::countNonZero(inside_) > 0)
    s.insideMean = cv::mean(lum, inside_)[0], s.insideDetail = cv::mean(detail, inside_)[0];
  if (cv::countNonZero(outside_) > 0)
    s.outsideMean = cv::mean(lum, outside_)[0], s.outsideDetail = cv::mean(detail, outside_)[0];
  return s;
}

double LowerFaceMeter::lipSharpness(const cv::Mat& view) const {
  constexpr double kHalfWidthMm = 26, kHalfHeightMm = 12, kPercentile = 0.97, kSigmaPx = 0.6;
  const PartView& g = normalizer_.view();
  const glm::dvec2 a = g.toPixel(mouthCentre_ + glm::dvec2(-kHalfWidthMm, kHalfHeightMm)),
                   b = g.toPixel(mouthCentre_ + glm::dvec2(kHalfWidthMm, -kHalfHeightMm));
  const cv::Rect box = cv::Rect(cv::Point(static_cast<int>(std::floor(a.x)), static_cast<int>(std::floor(a.y))),
                                cv::Point(static_cast<int>(std::ceil(b.x)), static_cast<int>(std::ceil(b.y)))) &
                       cv::Rect(0, 0, view.cols, view.rows);
  if (box.width < 8 || box.height < 4) return NAN;
  cv::Mat lum = luminance(view), smooth, gx, gy, mag;
  cv::GaussianBlur(lum, smooth, cv::Size(), kSigmaPx);
  cv::Sobel(smooth, gx, CV_32F, 1, 0, 3, 0.125);
  cv::Sobel(smooth, gy, CV_32F, 0, 1, 3, 0.125);
  cv::magnitude(gx, gy, mag);
  std::vector<float> v;
  v.reserve(static_cast<size_t>(box.area()));
  for (int y = box.y; y < box.y + box.height; ++y) {
    const float* r = mag.ptr<float>(y);
    v.insert(v.end(), r + box.x, r + box.x + box.width);
  }
  auto k = v.begin() + static_cast<std::ptrdiff_t>(kPercentile * (v.size() - 1));
  std::nth_element(v.begin(), k, v.end());
  return *k * g.pxPerMm;
}

double LowerFaceMeter::chinMm(const cv::Mat& view) const {
  return measureChinMm(view, normalizer_.view(), mouthCentre_, options_);
}

}  // namespace thead::core
