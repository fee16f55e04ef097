#include "thead/player/PartOverlay.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "thead/base/Error.h"
#include "thead/model/HeadModel.h"

namespace thead::core {

namespace {

/// The pixels of the drawn box where both sample and face are seen: covered by the grid, the
/// mask's alpha 0.1..0.9 (8-bit mask, 255 = such a pixel).
cv::Mat softBorder(const cv::Mat& map, const cv::Mat& alpha) {
  cv::Mat out(alpha.size(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < alpha.rows; ++y) {
    const auto* mr = map.ptr<cv::Vec2f>(y);
    const uint8_t* ar = alpha.ptr<uint8_t>(y);
    uint8_t* o = out.ptr<uint8_t>(y);
    for (int x = 0; x < alpha.cols; ++x) o[x] = mr[x][0] >= 0 && ar[x] >= 25 && ar[x] <= 230 ? 255 : 0;
  }
  return out;
}

constexpr int kMinBorderPixels = 20;  // fewer soft-border pixels than this: nothing to match against

/// The colour match of a sample to the face under it: the luminance scaled by `gain` (0.5..2)
/// and a chroma shift (`offset`, per B, G, R, of zero luminance), each from the means over the
/// mask's soft border. A chroma shift rather than a gain per channel: GRID s1's warmest
/// recordings have a third of the blue of its coolest, and a blue gain of 2.3 that takes a warm
/// sample's yellow cast off its skin turns its lips magenta; a shift keeps the lips as much
/// redder than the skin as they were recorded.
struct ColourMatch {
  float gain = 1;
  cv::Vec3f offset{0, 0, 0};
  static float luma(float b, float g, float r) { return 0.114f * b + 0.587f * g + 0.299f * r; }
  /// Channel k of a pixel (B, G, R) matched, unclamped.
  float apply(const cv::Vec3b& p, int k) const { return p[k] + (gain - 1) * luma(p[0], p[1], p[2]) + offset[k]; }
};

ColourMatch colourMatch(const cv::Mat& src, const cv::Mat& face, const cv::Mat& border) {
  constexpr float kMinGain = 0.5f, kMaxGain = 2.0f;
  ColourMatch m;
  if (cv::countNonZero(border) < kMinBorderPixels) return m;
  const cv::Scalar ms = cv::mean(src, border), md = cv::mean(face, border);
  const float ys = ColourMatch::luma(ms[0], ms[1], ms[2]), yd = ColourMatch::luma(md[0], md[1], md[2]);
  if (ys <= 0) return m;
  m.gain = std::clamp(yd / ys, kMinGain, kMaxGain);
  for (int k = 0; k < 3; ++k) m.offset[k] = static_cast<float>(md[k] - ms[k]) - (m.gain - 1) * ys;
  return m;
}

/// Where the grain goes (float 0..1, the box's size): skin, as the soft border's median shows
/// it. Pixels redder than that skin by kLipRedness (the lips) or darker than kDarkShare of it
/// (the line between the lips, the cavity) get none: they are smooth in a recording too, and
/// noise there moves the lip edges an eye and the analysis read. lipsToo: the lips count (where
/// the sharpening goes: everything but the dark).
cv::Mat skinWeight(const cv::Mat& src, const cv::Mat& border, bool lipsToo = false) {
  constexpr float kLipRedness = 0.08f, kDarkShare = 0.8f;
  cv::Mat red(src.size(), CV_32F), lum(src.size(), CV_32F);
  for (int y = 0; y < src.rows; ++y) {
    const auto* s = src.ptr<cv::Vec3b>(y);
    float* r = red.ptr<float>(y);
    float* l = lum.ptr<float>(y);
    for (int x = 0; x < src.cols; ++x) {
      r[x] = (static_cast<float>(s[x][2]) - s[x][1]) / std::max(1.0f, static_cast<float>(s[x][2]));
      l[x] = 0.114f * s[x][0] + 0.587f * s[x][1] + 0.299f * s[x][2];
    }
  }
  std::vector<float> br, bl;
  for (int y = 0; y < src.rows; ++y)
    for (int x = 0; x < src.cols; ++x)
      if (border.at<uint8_t>(y, x)) br.push_back(red.at<float>(y, x)), bl.push_back(lum.at<float>(y, x));
  cv::Mat w(src.size(), CV_32F, cv::Scalar(1));
  if (static_cast<int>(br.size()) < kMinBorderPixels) return w;
  std::nth_element(br.begin(), br.begin() + br.size() / 2, br.end());
  std::nth_element(bl.begin(), bl.begin() + bl.size() / 2, bl.end());
  const float skinRed = br[br.size() / 2], skinLum = bl[bl.size() / 2];
  for (int y = 0; y < src.rows; ++y)
    for (int x = 0; x < src.cols; ++x) {
      const float byRed = 1.0f - (red.at<float>(y, x) - skinRed) / kLipRedness;
      const float byLum = (lum.at<float>(y, x) - kDarkShare * skinLum) / ((1 - kDarkShare) * skinLum * 0.5f);
      w.at<float>(y, x) = std::clamp(lipsToo ? byLum : std::min(byRed, byLum), 0.0f, 1.0f);
    }
  cv::GaussianBlur(w, w, cv::Size(), 1.0);
  return w;
}

/// src (8-bit BGR) unsharp-masked in place: src + amount (src - Gaussian(src, 1 px)), weighted
/// by skinWeight(..., lipsToo) so that the dark between the lips is left as it is.
void sharpenExceptDark(cv::Mat& src, const cv::Mat& border, float amount) {
  cv::Mat blur;
  cv::GaussianBlur(src, blur, cv::Size(), 1.0);
  const cv::Mat w = skinWeight(src, border, true);
  for (int y = 0; y < src.rows; ++y) {
    auto* s = src.ptr<cv::Vec3b>(y);
    const auto* b = blur.ptr<cv::Vec3b>(y);
    const float* wr = w.ptr<float>(y);
    for (int x = 0; x < src.cols; ++x) {
      const float k = amount * wr[x];
      for (int c = 0; c < 3; ++c) s[x][c] = cv::saturate_cast<uint8_t>(s[x][c] + k * (s[x][c] - b[x][c]));
    }
  }
}

}  // namespace

PartOverlay::PartOverlay(const PartNormalizer& n, cv::Mat alpha, int step) : normalizer_(n), view_(n.view()) {
  THEAD_ASSERT(step >= 1, "the grid step is at least one pixel");
  if (alpha.empty()) alpha = cv::Mat(view_.height, view_.width, CV_8U, cv::Scalar(255));
  if (alpha.channels() != 1) cv::cvtColor(alpha, alpha, cv::COLOR_BGR2GRAY);
  if (alpha.depth() != CV_8U) alpha.convertTo(alpha, CV_8U, alpha.depth() == CV_32F ? 255.0 : 1.0);
  if (alpha.cols != view_.width || alpha.rows != view_.height)
    throw DataError("the alpha mask of \"" + view_.part + "\" is " + std::to_string(alpha.cols) + "x" +
                    std::to_string(alpha.rows) + ", its samples " + std::to_string(view_.width) + "x" +
                    std::to_string(view_.height));
  alpha_ = alpha;
  // Grid columns at 0, step, ..., and the last pixel centre.
  std::vector<int> us, vs;
  for (int u = 0; u < view_.width - 1; u += step) us.push_back(u);
  us.push_back(view_.width - 1);
  for (int v = 0; v < view_.height - 1; v += step) vs.push_back(v);
  vs.push_back(view_.height - 1);
  cols_ = static_cast<int>(us.size()), rows_ = static_cast<int>(vs.size());
  for (int v : vs)
    for (int u : us) {
      points_.push_back(n.surfacePoint(u, v));
      uv_.emplace_back(static_cast<float>(u), static_cast<float>(v));
    }
  mesh_.positions.reserve(points_.size());
  for (size_t i = 0; i < points_.size(); ++i) {
    mesh_.positions.emplace_back(points_[i]);
    // Texture coordinates of the renderer: u to the right, v up, texel centres at (i + 0.5) / n.
    mesh_.texcoords.emplace_back((uv_[i].x + 0.5f) / view_.width, 1.0f - (uv_[i].y + 0.5f) / view_.height);
  }
  for (int r = 0; r + 1 < rows_; ++r)
    for (int c = 0; c + 1 < cols_; ++c) {
      const unsigned a = r * cols_ + c, b = a + 1, d = a + cols_, e = d + 1;
      // Counter-clockwise seen from the front (head z towards the viewer, y up, rows going down).
      mesh_.triangles.push_back({a, d, b});
      mesh_.triangles.push_back({b, d, e});
    }
}

cv::Mat PartOverlay::withAlpha(const cv::Mat& sample) const {
  THEAD_ASSERT(sample.type() == CV_8UC3 && sample.cols == view_.width && sample.rows == view_.height,
               "a BGR sample of the view's size");
  cv::Mat out;
  const cv::Mat ch[] = {sample, alpha_};
  cv::Mat planes[4];
  cv::split(sample, planes);
  planes[3] = alpha_;
  cv::merge(planes, 4, out);
  (void)ch;
  return out;
}

cv::Mat PartOverlay::matchColour(const cv::Mat& sample, const cv::Mat& reference) const {
  THEAD_ASSERT(sample.type() == CV_8UC3 && reference.type() == CV_8UC3 && sample.size() == reference.size(),
               "BGR images of the view's size");
  const ColourMatch m = colourMatch(sample, reference, (alpha_ >= 25) & (alpha_ <= 230));
  cv::Mat out(sample.size(), CV_8UC3);
  for (int y = 0; y < sample.rows; ++y) {
    const auto* s = sample.ptr<cv::Vec3b>(y);
    auto* d = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < sample.cols; ++x)
      for (int k = 0; k < 3; ++k) d[x][k] = cv::saturate_cast<uint8_t>(m.apply(s[x], k));
  }
  return out;
}

void PartOverlay::draw(cv::Mat& frame, const cv::Mat& sample, const Pose& pose, const CameraIntrinsics& camera,
                       const OverlayBlend& blend) const {
  THEAD_ASSERT(frame.type() == CV_8UC3, "frames are 8-bit BGR");
  THEAD_ASSERT(sample.type() == CV_8UC3 && sample.cols == view_.width && sample.rows == view_.height,
               "a BGR sample of the view's size");
  const glm::dmat4 m = pose.headToCamera();
  std::vector<glm::vec2> q(points_.size());
  std::vector<char> ok(points_.size());
  float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
  for (size_t i = 0; i < points_.size(); ++i) {
    const glm::dvec4 c = m * glm::dvec4(points_[i], 1.0);
    ok[i] = c.z > 1.0;
    if (!ok[i]) continue;
    const glm::dvec2 p = camera.project(glm::dvec3(c));
    q[i] = glm::vec2(p);
    x0 = std::min(x0, q[i].x), y0 = std::min(y0, q[i].y), x1 = std::max(x1, q[i].x), y1 = std::max(y1, q[i].y);
  }
  const int bx0 = std::max(0, static_cast<int>(std::ceil(x0))), by0 = std::max(0, static_cast<int>(std::ceil(y0)));
  const int bx1 = std::min(frame.cols - 1, static_cast<int>(std::floor(x1))),
            by1 = std::min(frame.rows - 1, static_cast<int>(std::floor(y1)));
  if (bx0 > bx1 || by0 > by1) return;
  const int bw = bx1 - bx0 + 1, bh = by1 - by0 + 1;
  // Where each covered frame pixel reads the sample (-1: not covered). A pixel on an edge shared
  // by two triangles is written twice with the same value, so nothing is blended twice.
  cv::Mat map(bh, bw, CV_32FC2, cv::Scalar(-1, -1));
  auto tri = [&](size_t ia, size_t ib, size_t ic) {
    if (!ok[ia] || !ok[ib] || !ok[ic]) return;
    const glm::vec2 a = q[ia], b = q[ib], c = q[ic];
    const float area = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
    if (std::abs(area) < 1e-9f) return;
    const int tx0 = std::max(bx0, static_cast<int>(std::ceil(std::min({a.x, b.x, c.x}) - 1e-3f)));
    const int tx1 = std::min(bx1, static_cast<int>(std::floor(std::max({a.x, b.x, c.x}) + 1e-3f)));
    const int ty0 = std::max(by0, static_cast<int>(std::ceil(std::min({a.y, b.y, c.y}) - 1e-3f)));
    const int ty1 = std::min(by1, static_cast<int>(std::floor(std::max({a.y, b.y, c.y}) + 1e-3f)));
    const float inv = 1.0f / area;
    const float eps = -1e-4f;
    for (int y = ty0; y <= ty1; ++y) {
      auto* row = map.ptr<cv::Vec2f>(y - by0);
      for (int x = tx0; x <= tx1; ++x) {
        const float px = static_cast<float>(x), py = static_cast<float>(y);
        const float l1 = ((c.x - b.x) * (py - b.y) - (px - b.x) * (c.y - b.y)) * inv;
        const float l2 = ((a.x - c.x) * (py - c.y) - (px - c.x) * (a.y - c.y)) * inv;
        const float l3 = 1 - l1 - l2;
        if (l1 < eps || l2 < eps || l3 < eps) continue;
        const glm::vec2 s = l1 * uv_[ia] + l2 * uv_[ib] + l3 * uv_[ic];
        row[x - bx0] = cv::Vec2f(s.x, s.y);
      }
    }
  };
  for (int r = 0; r + 1 < rows_; ++r)
    for (int c = 0; c + 1 < cols_; ++c) {
      const size_t a = static_cast<size_t>(r) * cols_ + c, b = a + 1, d = a + cols_, e = d + 1;
      tri(a, d, b);
      tri(b, d, e);
    }
  cv::Mat src, alpha;
  cv::remap(sample, src, map, cv::noArray(), cv::INTER_CUBIC, cv::BORDER_REPLICATE);
  cv::remap(alpha_, alpha, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  const cv::Rect box(bx0, by0, bw, bh);
  const cv::Mat covered =
      blend.matchColour || blend.grainSd > 0 || blend.sharpen > 0 ? softBorder(map, alpha) : cv::Mat();
  if (blend.sharpen > 0) sharpenExceptDark(src, covered, static_cast<float>(blend.sharpen));
  ColourMatch match;
  if (blend.matchColour) match = colourMatch(src, frame(box), covered);
  cv::Mat grain;
  if (blend.grainSd > 0) grain = grainNoise(src.size(), blend.grainSd, blend.grainSeed).mul(skinWeight(src, covered));
  for (int y = 0; y < bh; ++y) {
    const auto* mr = map.ptr<cv::Vec2f>(y);
    const auto* sr = src.ptr<cv::Vec3b>(y);
    const uint8_t* ar = alpha.ptr<uint8_t>(y);
    const float* gr = grain.empty() ? nullptr : grain.ptr<float>(y);
    auto* dr = frame.ptr<cv::Vec3b>(y + by0) + bx0;
    for (int x = 0; x < bw; ++x) {
      if (mr[x][0] < 0 || ar[x] == 0) continue;
      const float a = ar[x] / 255.0f;
      const float g = gr ? gr[x] : 0.0f;
      for (int k = 0; k < 3; ++k)
        dr[x][k] = static_cast<uint8_t>(std::clamp(
            a * std::clamp(match.apply(sr[x], k) + g, 0.0f, 255.0f) + (1 - a) * dr[x][k] + 0.5f, 0.0f, 255.0f));
    }
  }
}

cv::Mat PartOverlay::frameAlpha(cv::Size size, const Pose& pose, const CameraIntrinsics& camera) const {
  const cv::Mat white(view_.height, view_.width, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::Mat cover(size, CV_8UC3, cv::Scalar(0, 0, 0)), grey;
  OverlayBlend plain;
  plain.matchColour = false;
  draw(cover, white, pose, camera, plain);
  cv::cvtColor(cover, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

double seamGradient(const cv::Mat& frame, const PartOverlay& overlay, const Pose& pose,
                    const CameraIntrinsics& camera) {
  cv::Mat g = overlay.frameAlpha(frame.size(), pose, camera), gx, gy, mag;
  const cv::Mat band = (g > 25) & (g < 230);
  if (cv::countNonZero(band) == 0) return NAN;
  cv::cvtColor(frame, g, cv::COLOR_BGR2GRAY);
  cv::Sobel(g, gx, CV_32F, 1, 0);
  cv::Sobel(g, gy, CV_32F, 0, 1);
  cv::magnitude(gx, gy, mag);
  return cv::mean(mag, band)[0] / 8;  // Sobel's 3x3 kernel sums to 8 over a unit step
}

cv::Mat grainNoise(cv::Size size, double sd, uint64_t seed) {
  // White noise, blurred to the grain of a recording (a pixel-wide speck survives a video
  // encoder better than single-pixel noise), scaled to sd.
  constexpr double kGrainBlurPx = 0.7;
  constexpr int kPad = 3;
  cv::Mat white(size.height + 2 * kPad, size.width + 2 * kPad, CV_32F), blurred;
  cv::RNG rng(seed ^ 0x9e3779b97f4a7c15ULL);
  rng.fill(white, cv::RNG::NORMAL, 0.0, 1.0);
  cv::GaussianBlur(white, blurred, cv::Size(), kGrainBlurPx);
  // The sd of unit white noise blurred so: the root of the sum of the kernel's squared weights.
  const cv::Mat k = cv::getGaussianKernel(2 * kPad + 1, kGrainBlurPx, CV_64F);
  const double gain = cv::norm(k) * cv::norm(k);
  return blurred(cv::Rect(kPad, kPad, size.width, size.height)) * (sd / gain);
}

double partSharpen(const std::string& part, Resampling resampling) {
  if (part != parts::kMouth) return 0.0;
  return resampling == Resampling::Linear ? kMouthSharpen : kMouthSharpenCubic;
}

cv::Mat withGrain(const cv::Mat& bgr, double sd, uint64_t seed) {
  THEAD_ASSERT(bgr.type() == CV_8UC3, "8-bit BGR");
  const cv::Mat g = grainNoise(bgr.size(), sd, seed);
  cv::Mat out(bgr.size(), CV_8UC3);
  for (int y = 0; y < bgr.rows; ++y) {
    const auto* s = bgr.ptr<cv::Vec3b>(y);
    const float* n = g.ptr<float>(y);
    auto* d = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < bgr.cols; ++x)
      for (int k = 0; k < 3; ++k) d[x][k] = cv::saturate_cast<uint8_t>(s[x][k] + n[x]);
  }
  return out;
}

void pasteFeathered(cv::Mat& frame, const cv::Mat& crop, cv::Point origin, int feather) {
  THEAD_ASSERT(frame.type() == CV_8UC3 && crop.type() == CV_8UC3, "8-bit BGR images");
  const cv::Rect r = cv::Rect(origin, crop.size()) & cv::Rect(0, 0, frame.cols, frame.rows);
  // A side on the frame's own edge is not feathered: nothing beyond it to blend into (a crop
  // down to the bottom edge would otherwise fade its shoulders into the backdrop's).
  constexpr int kFar = 1 << 20;
  const bool top = origin.y > 0, bottom = origin.y + crop.rows < frame.rows;
  const bool left = origin.x > 0, right = origin.x + crop.cols < frame.cols;
  for (int y = r.y; y < r.y + r.height; ++y) {
    const int cy = y - origin.y;
    const int dy = std::min(top ? cy : kFar, bottom ? crop.rows - 1 - cy : kFar);
    const auto* sr = crop.ptr<cv::Vec3b>(cy);
    auto* dr = frame.ptr<cv::Vec3b>(y);
    for (int x = r.x; x < r.x + r.width; ++x) {
      const int cx = x - origin.x;
      const int d = std::min({dy, left ? cx : kFar, right ? crop.cols - 1 - cx : kFar});
      if (feather <= 0 || d >= feather) {
        dr[x] = sr[cx];
        continue;
      }
      const int a = 255 * (d + 1) / (feather + 1);
      for (int k = 0; k < 3; ++k) dr[x][k] = static_cast<uint8_t>((sr[cx][k] * a + dr[x][k] * (255 - a) + 127) / 255);
    }
  }
}

}  // namespace thead::core
