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

double detailCorrelation(const cv::Mat& bgrA, const cv::Mat& bgrB, const cv::Mat& mask, double sigmaPx) {
  THEAD_ASSERT(bgrA.size() == bgrB.size() && mask.size() == bgrA.size() && mask.type() == CV_8U,
               "two pictures and a mask of one size");
  auto highPass = [&](const cv::Mat& bgr) {
    cv::Mat lum = luminance(bgr), blur;
    cv::GaussianBlur(lum, blur, cv::Size(), sigmaPx);
    return cv::Mat(lum - blur);
  };
  const cv::Mat a = highPass(bgrA), b = highPass(bgrB);
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  int64_t n = 0;
  for (int y = 0; y < a.rows; ++y) {
    const float *pa = a.ptr<float>(y), *pb = b.ptr<float>(y);
    const uchar* m = mask.ptr<uchar>(y);
    for (int x = 0; x < a.cols; ++x)
      if (m[x]) sa += pa[x], sb += pb[x], saa += pa[x] * pa[x], sbb += pb[x] * pb[x], sab += pa[x] * pb[x], ++n;
  }
  if (n < 2) return NAN;
  const double va = saa - sa * sa / n, vb = sbb - sb * sb / n;
  if (!(va > 0 && vb > 0)) return NAN;
  return (sab - sa * sb / n) / std::sqrt(va * vb);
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
  // The skin: the opaque mask but the lips (cheeks and chin), and the clear face around it.
  skinInside_ = opaque.clone();
  skinOutside_ = clear.clone();
  const cv::Rect lips = lipBox();
  if (lips.area() > 0) skinInside_(lips).setTo(0), skinOutside_(lips).setTo(0);
  if (lips.width >= 8 && lips.height >= 4) {  // else no lips to measure: lipSharpness is NaN
    lipMask_ = cv::Mat::zeros(alpha_.size(), CV_8U);
    lipMask_(lips).setTo(255);
  }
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

namespace {

/// The luminance's gradient magnitude (grey levels a pixel, Sobel) after a Gaussian of sigmaPx.
cv::Mat gradientMagnitude(const cv::Mat& view, double sigmaPx) {
  cv::Mat smooth, gx, gy, mag;
  cv::GaussianBlur(luminance(view), smooth, cv::Size(), sigmaPx);
  cv::Sobel(smooth, gx, CV_32F, 1, 0, 3, 0.125);
  cv::Sobel(smooth, gy, CV_32F, 0, 1, 3, 0.125);
  cv::magnitude(gx, gy, mag);
  return mag;
}

/// The percentile of a float map over the non-zero pixels of an 8-bit mask; NaN over fewer than 16.
double percentileOver(const cv::Mat& map, const cv::Mat& where, double percentile) {
  if (cv::countNonZero(where) < 16) return NAN;
  std::vector<float> v;
  for (int y = 0; y < map.rows; ++y) {
    const float* r = map.ptr<float>(y);
    const uchar* m = where.ptr<uchar>(y);
    for (int x = 0; x < map.cols; ++x)
      if (m[x]) v.push_back(r[x]);
  }
  auto k = v.begin() + static_cast<std::ptrdiff_t>(percentile * (v.size() - 1));
  std::nth_element(v.begin(), k, v.end());
  return *k;
}

constexpr double kSharpnessSigmaPx = 0.6;

}  // namespace

cv::Rect LowerFaceMeter::lipBox() const {
  constexpr double kHalfWidthMm = 26, kHalfHeightMm = 12;
  const PartView& g = normalizer_.view();
  const glm::dvec2 a = g.toPixel(mouthCentre_ + glm::dvec2(-kHalfWidthMm, kHalfHeightMm)),
                   b = g.toPixel(mouthCentre_ + glm::dvec2(kHalfWidthMm, -kHalfHeightMm));
  return cv::Rect(cv::Point(static_cast<int>(std::floor(a.x)), static_cast<int>(std::floor(a.y))),
                  cv::Point(static_cast<int>(std::ceil(b.x)), static_cast<int>(std::ceil(b.y)))) &
         cv::Rect(0, 0, g.width, g.height);
}

double LowerFaceMeter::lipSharpness(const cv::Mat& view) const {
  constexpr double kPercentile = 0.97;
  if (lipMask_.empty()) return NAN;
  THEAD_ASSERT(view.size() == lipMask_.size(), "a view from LowerFaceMeter::normalize");
  return percentileOver(gradientMagnitude(view, kSharpnessSigmaPx), lipMask_, kPercentile) * normalizer_.view().pxPerMm;
}

SkinSharpness LowerFaceMeter::skinSharpness(const cv::Mat& view) const {
  constexpr double kPercentile = 0.9;
  THEAD_ASSERT(view.size() == alpha_.size(), "a view from LowerFaceMeter::normalize");
  const double perMm = normalizer_.view().pxPerMm;
  const cv::Mat mag = gradientMagnitude(view, kSharpnessSigmaPx);  // once for both regions
  return {percentileOver(mag, skinInside_, kPercentile) * perMm,
          percentileOver(mag, skinOutside_, kPercentile) * perMm};
}

FaceColours LowerFaceMeter::colours(const cv::Mat& view) const {
  constexpr double kLipShare = 0.25;  // the reddest quarter of the lips' box
  constexpr int kMinPixels = 16;
  THEAD_ASSERT(view.type() == CV_8UC3 && view.size() == alpha_.size(), "a view from LowerFaceMeter::normalize");
  FaceColours c;
  auto mean = [&](const cv::Mat& where) {
    if (cv::countNonZero(where) < kMinPixels) return cv::Vec3d(NAN, NAN, NAN);
    const cv::Scalar m = cv::mean(view, where);
    return cv::Vec3d(m[0], m[1], m[2]);
  };
  c.skinInside = mean(skinInside_);
  c.outside = mean(skinOutside_);
  if (lipMask_.empty()) return c;
  const cv::Rect box = lipBox();
  std::vector<std::pair<float, cv::Vec3b>> px;
  px.reserve(box.area());
  for (int y = box.y; y < box.y + box.height; ++y) {
    const auto* r = view.ptr<cv::Vec3b>(y);
    for (int x = box.x; x < box.x + box.width; ++x)
      px.emplace_back((static_cast<float>(r[x][2]) - r[x][1]) / std::max(1.0f, static_cast<float>(r[x][2])), r[x]);
  }
  const size_t keep = static_cast<size_t>(kLipShare * px.size());
  if (static_cast<int>(keep) < kMinPixels) return c;
  std::nth_element(px.begin(), px.begin() + keep, px.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  cv::Vec3d sum(0, 0, 0);
  for (size_t i = 0; i < keep; ++i) sum += cv::Vec3d(px[i].second[0], px[i].second[1], px[i].second[2]);
  c.lips = sum / static_cast<double>(keep);
  return c;
}

double LowerFaceMeter::chinMm(const cv::Mat& view) const {
  return measureChinMm(view, normalizer_.view(), mouthCentre_, options_);
}

}  // namespace thead::core
