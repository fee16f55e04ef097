#include "thead/analysis/PoseStudy.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <glm/geometric.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "thead/analysis/Posit.h"
#include "thead/base/Error.h"
#include "thead/base/Random.h"
#include "thead/plot/Chart.h"

namespace thead::core {
namespace {

double angleError(const Pose& a, const Pose& b) {
  glm::dvec3 d = glm::abs(a.rotationDeg - b.rotationDeg);
  return std::max({d.x, d.y, d.z});
}

/// solvePnP's answer as a Pose of Pose.h.
Pose fromOpenCv(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat r;
  cv::Rodrigues(rvec, r);
  glm::dmat3 rc;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) rc[k][i] = r.at<double>(i, k);
  return Pose::fromCameraRotation(rc, {tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)});
}

}  // namespace

bool PoseStudyOptions::isValid(std::string* why) const {
  if (perturbationsPx.empty()) {
    if (why) *why = "no perturbations";
    return false;
  }
  for (double p : perturbationsPx)
    if (!(p >= 0 && p <= 20)) {
      if (why) *why = "perturbations must be 0..20 pixels";
      return false;
    }
  if (samples < 0) {
    if (why) *why = "samples must be 0 (all) or more";
    return false;
  }
  return camera.isValid(why);
}

PoseStudy runPoseStudy(const std::vector<glm::dvec3>& points, const PoseStudyOptions& o) {
  std::string why;
  if (!o.isValid(&why)) throw DataError("pose study: " + why);
  if (points.size() != 6) throw DataError("the pose study takes the six pose points (eye corners, nostrils)");
  std::vector<glm::dvec3> model = points;
  if (o.coplanar) {
    // Least-squares plane through the points: its normal is the direction of least spread.
    glm::dvec3 c(0.0);
    for (const auto& p : model) c += p / 6.0;
    cv::Mat a(6, 3, CV_64F);
    for (int i = 0; i < 6; ++i)
      a.at<double>(i, 0) = model[i].x - c.x, a.at<double>(i, 1) = model[i].y - c.y,
                      a.at<double>(i, 2) = model[i].z - c.z;
    cv::SVD svd(a);
    glm::dvec3 nrm(svd.vt.at<double>(2, 0), svd.vt.at<double>(2, 1), svd.vt.at<double>(2, 2));
    for (auto& p : model) p -= glm::dot(p - c, nrm) * nrm;
  }
  Pose truth = o.truePose;
  if (truth.translationMm == glm::dvec3(0.0))
    truth = Pose::articulated({5, 5, 0}, {0, -45, -95}, {0, 0, 0}, {0, -30, 800});
  const std::vector<glm::dvec2> exact = projectPoints(model, truth, o.camera);
  const int64_t all = 531441;  // 9^6
  const int64_t count = o.samples == 0 ? all : o.samples;
  std::vector<cv::Point3d> obj;
  for (const auto& p : model) obj.emplace_back(p.x, p.y, p.z);
  cv::Mat k = (cv::Mat_<double>(3, 3) << o.camera.fx, 0, o.camera.cx, 0, o.camera.fy, o.camera.cy, 0, 0, 1);
  const std::vector<std::pair<std::string, int>> methods{{"posit", -1},
                                                         {"posit+lm", -2},
                                                         {"ippe", cv::SOLVEPNP_IPPE},
                                                         {"sqpnp", cv::SOLVEPNP_SQPNP},
                                                         {"iterative", cv::SOLVEPNP_ITERATIVE}};
  PoseStudy study;
  for (double pert : o.perturbationsPx) {
    for (const auto& [name, flag] : methods) {
      if (flag >= 0 && !o.withOpenCv) continue;
      SplitMix64 rng(o.seed * 1315423911ull + static_cast<uint64_t>(pert * 1000));
      PoseStudyRow row;
      row.method = name;
      row.perturbationPx = pert;
      double secs = 0, sumA = 0, sumD = 0;
      std::vector<glm::dvec2> img(6);
      std::vector<cv::Point2d> imgCv(6);
      for (int64_t c = 0; c < count; ++c) {
        int64_t code = o.samples == 0 ? c : static_cast<int64_t>(rng.next() % all);
        for (int i = 0; i < 6; ++i) {
          int off = static_cast<int>(code % 9);
          code /= 9;
          img[i] = exact[i] + glm::dvec2((off % 3 - 1) * pert, (off / 3 - 1) * pert);
          imgCv[i] = {img[i].x, img[i].y};
        }
        Pose est;
        auto t0 = std::chrono::steady_clock::now();
        if (flag < 0) {
          PositOptions po;
          po.refine = flag == -2;  // the thesis's POSIT alone, or polished by Levenberg-Marquardt
          est = estimatePosePosit(model, img, o.camera, po).pose;
        } else {
          cv::Mat rvec, tvec;
          // IPPE assumes planar points: it works on their best plane (ours are close to one).
          bool ok = false;
          try {
            ok = cv::solvePnP(obj, imgCv, k, cv::noArray(), rvec, tvec, false, flag);
          } catch (const cv::Exception&) {
            ok = false;  // IPPE refuses points off a plane
          }
          if (!ok) continue;
          est = fromOpenCv(rvec, tvec);
        }
        secs += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        double a = angleError(est, truth), d = std::abs(est.translationMm.z - truth.translationMm.z);
        sumA += a, sumD += d;
        row.maxAngleDeg = std::max(row.maxAngleDeg, a);
        row.maxDepthMm = std::max(row.maxDepthMm, d);
        ++row.solved;
      }
      if (row.solved) {
        row.meanAngleDeg = sumA / row.solved;
        row.meanDepthMm = sumD / row.solved;
        row.microsecondsPerPose = 1e6 * secs / row.solved;
      }
      study.rows.push_back(row);
    }
  }
  return study;
}

std::string PoseStudy::table() const {
  std::string out = "method     error px  poses    angle mean  angle max  depth mean  depth max   us/pose\n";
  char b[256];
  for (const auto& r : rows) {
    std::snprintf(b, sizeof b, "%-10s %8.2f %7d %10.3f %10.3f %11.2f %10.2f %9.1f\n", r.method.c_str(),
                  r.perturbationPx, r.solved, r.meanAngleDeg, r.maxAngleDeg, r.meanDepthMm, r.maxDepthMm,
                  r.microsecondsPerPose);
    out += b;
  }
  return out;
}

void writePoseStudyPlot(const PoseStudy& study, const std::string& path) {
  std::vector<ChartSeries> series;
  std::vector<std::string> names;
  for (const auto& r : study.rows)
    if (std::find(names.begin(), names.end(), r.method) == names.end()) names.push_back(r.method);
  for (size_t i = 0; i < names.size(); ++i) {
    ChartSeries s;
    s.name = names[i] + " (mean)";
    s.color = paletteColor(i);
    for (const auto& r : study.rows)
      if (r.method == names[i] && r.solved > 0) s.x.push_back(r.perturbationPx), s.y.push_back(r.meanAngleDeg);
    if (!s.x.empty()) series.push_back(s);  // a method that solved nothing is left out
  }
  ChartOptions co;
  co.title = "Pose error against feature-point error (Fig. 2.24)";
  co.xLabel = "feature point error (pixels)";
  co.yLabel = "largest angle error (degrees)";
  co.yMin = 0;
  writePng(path, renderChart(co, series));
}

}  // namespace thead::core
