#include "thead/samples/PartNormalizer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "thead/base/Error.h"

namespace thead::core {

PartNormalizer::PartNormalizer(const HeadModel& model, const std::string& partName, double pxPerMm, glm::dvec2 offsetMm,
                               double marginMm) {
  const HeadPart* part = model.part(partName);
  if (!part) throw DataError("the head model has no part \"" + partName + "\"");
  if (!(pxPerMm > 0)) throw DataError("the resolution of a normalized view must be positive");
  glm::dvec2 lo(std::numeric_limits<double>::max()), hi(std::numeric_limits<double>::lowest());
  for (const auto& v : part->vertices) {
    lo = glm::min(lo, glm::dvec2(v.x, v.y) + offsetMm);
    hi = glm::max(hi, glm::dvec2(v.x, v.y) + offsetMm);
  }
  lo -= marginMm, hi += marginMm;
  view_.part = partName;
  view_.pxPerMm = pxPerMm;
  view_.offsetMm = offsetMm;
  auto even = [](double mm, double s) { return std::max(2, 2 * static_cast<int>(std::ceil(mm * s / 2))); };
  view_.width = even(hi.x - lo.x, pxPerMm);
  view_.height = even(hi.y - lo.y, pxPerMm);
  // Centre the part in the (rounded-up) pixel grid.
  const glm::dvec2 centre = 0.5 * (lo + hi);
  view_.originMm = {centre.x - 0.5 * view_.width / pxPerMm, centre.y + 0.5 * view_.height / pxPerMm};

  // Rasterize the frontal view of the part's polygons into a depth map (largest z = nearest the
  // viewer where the surface folds).
  const int w = view_.width, h = view_.height;
  cv::Mat depth(h, w, CV_64F, cv::Scalar(std::numeric_limits<double>::lowest()));
  coverage_ = cv::Mat::zeros(h, w, CV_8U);
  auto px = [&](const glm::dvec3& v) { return view_.toPixel(glm::dvec2(v.x, v.y) + offsetMm); };
  for (const auto& face : part->faces) {
    for (size_t k = 1; k + 1 < face.size(); ++k) {
      const glm::dvec3 &A = part->vertices[face[0]], &B = part->vertices[face[k]], &C = part->vertices[face[k + 1]];
      const glm::dvec2 a = px(A), b = px(B), c = px(C);
      const double area = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
      if (std::abs(area) < 1e-12) continue;
      const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x, b.x, c.x}))));
      const int x1 = std::min(w - 1, static_cast<int>(std::ceil(std::max({a.x, b.x, c.x}))));
      const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y, b.y, c.y}))));
      const int y1 = std::min(h - 1, static_cast<int>(std::ceil(std::max({a.y, b.y, c.y}))));
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const glm::dvec2 p(x + 0.5, y + 0.5);
          const double l1 = ((c.x - b.x) * (p.y - b.y) - (p.x - b.x) * (c.y - b.y)) / area;
          const double l2 = ((a.x - c.x) * (p.y - c.y) - (p.x - c.x) * (a.y - c.y)) / area;
          const double l3 = 1 - l1 - l2;
          const double eps = -1e-9;
          if (l1 < eps || l2 < eps || l3 < eps) continue;
          const double z = l1 * A.z + l2 * B.z + l3 * C.z;
          double& d = depth.at<double>(y, x);
          if (z > d) d = z;
          coverage_.at<uint8_t>(y, x) = 255;
        }
    }
  }
  // Span the surface across the opening and out to the corners: uncovered pixels take the mean
  // of their known neighbours, ring by ring inwards from the covered ones, then relax.
  cv::Mat known = coverage_.clone();
  if (cv::countNonZero(known) == 0) throw DataError("the part \"" + partName + "\" has no polygons to normalize");
  std::vector<cv::Point> pending;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (!known.at<uint8_t>(y, x)) pending.emplace_back(x, y);
  const cv::Point nb[4] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  while (!pending.empty()) {
    std::vector<std::pair<cv::Point, double>> fill;
    std::vector<cv::Point> still;
    for (const auto& p : pending) {
      double sum = 0;
      int n = 0;
      for (const auto& d : nb) {
        cv::Point q = p + d;
        if (q.x < 0 || q.y < 0 || q.x >= w || q.y >= h || !known.at<uint8_t>(q)) continue;
        sum += depth.at<double>(q), ++n;
      }
      if (n)
        fill.push_back({p, sum / n});
      else
        still.push_back(p);
    }
    for (const auto& [p, z] : fill) depth.at<double>(p) = z, known.at<uint8_t>(p) = 255;
    pending.swap(still);
  }
  for (int it = 0; it < 200; ++it)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        if (coverage_.at<uint8_t>(y, x)) continue;
        double sum = 0;
        int n = 0;
        for (const auto& d : nb) {
          cv::Point q(x + d.x, y + d.y);
          if (q.x < 0 || q.y < 0 || q.x >= w || q.y >= h) continue;
          sum += depth.at<double>(q), ++n;
        }
        depth.at<double>(y, x) = sum / n;
      }
  points_.resize(static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      glm::dvec2 mm = view_.toMm({x + 0.5, y + 0.5});
      points_[static_cast<size_t>(y) * w + x] = glm::dvec3(mm.x, mm.y, depth.at<double>(y, x));
    }
}

cv::Mat PartNormalizer::sourceMap(const Pose& pose, const CameraIntrinsics& camera) const {
  cv::Mat map(view_.height, view_.width, CV_32FC2);
  const glm::dmat4 m = pose.headToCamera();
  for (int y = 0; y < view_.height; ++y) {
    auto* row = map.ptr<cv::Vec2f>(y);
    for (int x = 0; x < view_.width; ++x) {
      const glm::dvec3& p = points_[static_cast<size_t>(y) * view_.width + x];
      const glm::dvec3 c(m[0][0] * p.x + m[1][0] * p.y + m[2][0] * p.z + m[3][0],
                         m[0][1] * p.x + m[1][1] * p.y + m[2][1] * p.z + m[3][1],
                         m[0][2] * p.x + m[1][2] * p.y + m[2][2] * p.z + m[3][2]);
      const glm::dvec2 q = camera.project(c);
      // The camera's pixel coordinates put pixel centres at integers, as remap wants them.
      row[x] = cv::Vec2f(static_cast<float>(q.x), static_cast<float>(q.y));
    }
  }
  return map;
}

const char* resamplingName(Resampling r) {
  switch (r) {
    case Resampling::Linear:
      return "linear";
    case Resampling::Cubic:
      return "cubic";
    case Resampling::Lanczos:
      return "lanczos";
  }
  return "linear";
}

std::optional<Resampling> parseResampling(const std::string& name) {
  for (Resampling r : {Resampling::Linear, Resampling::Cubic, Resampling::Lanczos})
    if (name == resamplingName(r)) return r;
  return std::nullopt;
}

cv::Mat PartNormalizer::normalize(const cv::Mat& frame, const Pose& pose, const CameraIntrinsics& camera,
                                  Resampling resampling) const {
  const int interpolation = resampling == Resampling::Cubic     ? cv::INTER_CUBIC
                            : resampling == Resampling::Lanczos ? cv::INTER_LANCZOS4
                                                                : cv::INTER_LINEAR;
  cv::Mat out;
  cv::remap(frame, out, sourceMap(pose, camera), cv::noArray(), interpolation, cv::BORDER_REPLICATE);
  return out;
}

double matchedResolution(const CameraIntrinsics& camera, std::vector<double> depthsMm) {
  depthsMm.erase(std::remove_if(depthsMm.begin(), depthsMm.end(), [](double d) { return !(d > 1); }), depthsMm.end());
  if (depthsMm.empty()) throw DataError("no frame with a known pose to choose the sample resolution from");
  std::nth_element(depthsMm.begin(), depthsMm.begin() + depthsMm.size() / 2, depthsMm.end());
  return camera.pixelsPerMm(depthsMm[depthsMm.size() / 2]);
}

}  // namespace thead::core
