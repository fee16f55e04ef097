#include "thead/player/RecordedScene.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "thead/base/Error.h"

namespace thead::core {

namespace {

constexpr size_t kMaxAnchors = 400;
// The motion's reach, in the face's projected size: full to the chin and kFullSide half-widths
// either side of the face's centre (hair, ears), none from kNeckFade face heights below the chin
// (or the neck's landmark) and from kSideFade half-widths beside it.
constexpr double kFullSide = 1.6, kSideFade = 2.6, kNeckFade = 0.6;
constexpr double kMinNeckPx = 4;
// Above the outline's top: full for kAboveFull face heights (the hair), none from kAboveFade; and
// none at the frame's edges (whatever is there stays put), fading over kEdgePx.
constexpr double kAboveFull = 0.25, kAboveFade = 0.6,
                 kEdgePx = 8;  // a neck landmark projecting nearer the chin than this is not used

double smoothstep(double edge0, double edge1, double x) {
  const double t = std::clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

cv::Point2d projected(const CameraIntrinsics& camera, const Pose& pose, const glm::dvec3& p) {
  const glm::dvec2 q = camera.project(pose.toCamera(p));
  return {q.x, q.y};
}

/// The affine transform (2x3, CV_64F) that carries `from` onto `to` in least squares; empty when
/// the points do not determine one.
cv::Mat fitAffine(const std::vector<cv::Point2d>& from, const std::vector<cv::Point2d>& to) {
  cv::Mat a(static_cast<int>(from.size()), 3, CV_64F), bx(static_cast<int>(from.size()), 1, CV_64F),
      by(static_cast<int>(from.size()), 1, CV_64F);
  for (int i = 0; i < a.rows; ++i) {
    a.at<double>(i, 0) = from[i].x, a.at<double>(i, 1) = from[i].y, a.at<double>(i, 2) = 1;
    bx.at<double>(i) = to[i].x, by.at<double>(i) = to[i].y;
  }
  cv::Mat rx, ry;
  if (!cv::solve(a, bx, rx, cv::DECOMP_SVD) || !cv::solve(a, by, ry, cv::DECOMP_SVD)) return {};
  cv::Mat m(2, 3, CV_64F);
  for (int k = 0; k < 3; ++k) m.at<double>(0, k) = rx.at<double>(k), m.at<double>(1, k) = ry.at<double>(k);
  return m;
}

}  // namespace

RecordedScene::RecordedScene(cv::Mat scene, const Pose& recordedPose, const HeadModel& head,
                             const CameraIntrinsics& camera)
    : scene_(std::move(scene)), recordedPose_(recordedPose), camera_(camera) {
  if (scene_.type() != CV_8UC3 || scene_.cols != camera.width || scene_.rows != camera.height)
    throw DataError("the recorded scene must be an 8-bit BGR picture of the camera's size (" +
                    std::to_string(camera.width) + "x" + std::to_string(camera.height) + ")");
  const HeadPart* base = head.part(parts::kBase);
  if (!base || base->vertices.empty()) throw DataError("the head model has no base part to move the scene with");
  // The face's projected extent at the recorded pose, and its outline: the vertices on the
  // convex hull of their projections, whose motion the hair, ears and neck beyond it share.
  std::vector<cv::Point2f> q;
  q.reserve(base->vertices.size());
  for (const auto& v : base->vertices) {
    const cv::Point2d p = projected(camera, recordedPose, v);
    q.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
  }
  std::vector<int> hull;
  cv::convexHull(q, hull);
  if (hull.size() >= 3) {
    for (int i : hull) anchors_.push_back(base->vertices[static_cast<size_t>(i)]);
  } else {
    const size_t stride = std::max<size_t>(1, base->vertices.size() / kMaxAnchors);
    for (size_t i = 0; i < base->vertices.size(); i += stride) anchors_.push_back(base->vertices[i]);
  }
  // Where they project at the recorded pose, once (anchors behind the camera there dropped).
  std::vector<glm::dvec3> inFront;
  for (const auto& a : anchors_)
    if (recordedPose.toCamera(a).z > 1)
      inFront.push_back(a), anchorsRecorded_.push_back(projected(camera, recordedPose, a));
  anchors_ = std::move(inFront);
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& p : q)
    x0 = std::min<double>(x0, p.x), x1 = std::max<double>(x1, p.x), y0 = std::min<double>(y0, p.y),
    y1 = std::max<double>(y1, p.y);
  const double cx = 0.5 * (x0 + x1), half = std::max(1.0, 0.5 * (x1 - x0)), height = std::max(1.0, y1 - y0);
  // The motion is gone where the neck meets the shoulders (the head's landmark), else
  // kNeckFade face heights below the chin.
  double neck = y1 + kNeckFade * height;
  if (head.landmark(landmarks::kNeckBase)) {
    const double y = projected(camera, recordedPose, head.landmarkPosition(landmarks::kNeckBase)).y;
    if (y > y1 + kMinNeckPx) neck = y;
  }
  weight_.create(scene_.size(), CV_32F);
  for (int y = 0; y < weight_.rows; ++y) {
    const double wy = (1 - smoothstep(y1, neck, y)) *
                      smoothstep(y0 - kAboveFade * height, y0 - kAboveFull * height, y) * smoothstep(0, kEdgePx, y) *
                      smoothstep(0, kEdgePx, weight_.rows - 1 - y);
    float* w = weight_.ptr<float>(y);
    for (int x = 0; x < weight_.cols; ++x) {
      const double d = std::abs(x - cx) / half;
      w[x] = static_cast<float>(wy * (1 - smoothstep(kFullSide, kSideFade, d)) * smoothstep(0, kEdgePx, x) *
                                smoothstep(0, kEdgePx, weight_.cols - 1 - x));
    }
  }
}

cv::Mat RecordedScene::at(const Pose& pose) const {
  std::vector<cv::Point2d> from, to;
  for (size_t i = 0; i < anchors_.size(); ++i) {
    if (pose.toCamera(anchors_[i]).z <= 1) continue;  // behind the camera
    from.push_back(anchorsRecorded_[i]), to.push_back(projected(camera_, pose, anchors_[i]));
  }
  if (from.size() < 3) return scene_.clone();
  const cv::Mat m = fitAffine(from, to);
  if (m.empty()) return scene_.clone();
  cv::Mat inv;
  cv::invertAffineTransform(m, inv);
  const double* r0 = inv.ptr<double>(0);
  const double* r1 = inv.ptr<double>(1);
  // Each output pixel reads the scene where the head's motion, weighted, comes from.
  cv::Mat map(scene_.size(), CV_32FC2);
  for (int y = 0; y < map.rows; ++y) {
    auto* mr = map.ptr<cv::Vec2f>(y);
    const float* w = weight_.ptr<float>(y);
    for (int x = 0; x < map.cols; ++x) {
      const double sx = r0[0] * x + r0[1] * y + r0[2], sy = r1[0] * x + r1[1] * y + r1[2];
      mr[x] = cv::Vec2f(static_cast<float>(x + w[x] * (sx - x)), static_cast<float>(y + w[x] * (sy - y)));
    }
  }
  cv::Mat out;
  cv::remap(scene_, out, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return out;
}

cv::Mat RecordedScene::composite(const cv::Mat& rendered, const Pose& pose, cv::Mat* headWeight) const {
  THEAD_ASSERT(rendered.type() == CV_8UC3 && rendered.size() == scene_.size(), "a rendering of the camera's size");
  constexpr int kKeyDistance = 60;  // summed |B|, |G|, |R| from the key: nearer is uncovered
  const cv::Scalar k = key();
  cv::Mat covered(rendered.size(), CV_8U);
  for (int y = 0; y < rendered.rows; ++y) {
    const auto* p = rendered.ptr<cv::Vec3b>(y);
    uint8_t* c = covered.ptr<uint8_t>(y);
    for (int x = 0; x < rendered.cols; ++x)
      c[x] = std::abs(p[x][0] - k[0]) + std::abs(p[x][1] - k[1]) + std::abs(p[x][2] - k[2]) > kKeyDistance ? 255 : 0;
  }
  // Shrunk by kShrinkPx (the rasterized edge, which may hold some of the key, and the blur's
  // reach), then blurred: the feather lies inside the outline, none of the key shows.
  constexpr int kShrinkPx = 3;
  cv::Mat inner;
  cv::erode(covered, inner,
            cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * kShrinkPx + 1, 2 * kShrinkPx + 1)));
  cv::Mat alpha;
  inner.convertTo(alpha, CV_32F, 1.0 / 255);
  cv::GaussianBlur(alpha, alpha, cv::Size(), kFeatherPx);
  alpha.setTo(0, covered == 0);
  if (headWeight) *headWeight = alpha;
  cv::Mat out = at(pose);
  for (int y = 0; y < out.rows; ++y) {
    auto* o = out.ptr<cv::Vec3b>(y);
    const auto* p = rendered.ptr<cv::Vec3b>(y);
    const float* a = alpha.ptr<float>(y);
    for (int x = 0; x < out.cols; ++x) {
      const float w = a[x];
      if (w <= 0) continue;
      for (int ch = 0; ch < 3; ++ch)
        o[x][ch] = static_cast<uint8_t>(std::clamp(w * p[x][ch] + (1 - w) * o[x][ch] + 0.5f, 0.0f, 255.0f));
    }
  }
  return out;
}

}  // namespace thead::core
