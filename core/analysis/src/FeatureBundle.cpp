// Bundle adjustment of the feature points: alternating pose updates (POSIT polished by
// Levenberg-Marquardt, per frame) and point updates (Gauss-Newton per point, against every frame
// that sees it, with the prior), the points brought back to the prior's frame and size after
// each pass (the gauge: a similarity of the points is compensated by the poses).
#include "thead/analysis/FeatureBundle.h"

#include <cmath>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "thead/analysis/Posit.h"
#include "thead/base/Error.h"

namespace thead::core {

bool FeatureBundleOptions::isValid() const {
  return points.size() >= 4 && priorMm > 0 && maxFrames >= 30 && iterations >= 1 && outlierPx > 0 && observationPx > 0;
}

namespace {

struct Observation {
  size_t frame;  ///< index into the used frames
  size_t point;
  glm::dvec2 px;
  bool used = true;
};

/// The used frames' observations: frames found with every point, spread over the tracks.
std::vector<Observation> collect(const std::vector<FaceTrack>& tracks, const FeatureBundleOptions& o,
                                 std::vector<Pose>& poses) {
  struct Pick {
    const FaceFrame* f;
    std::vector<int> idx;
  };
  std::vector<Pick> all;
  for (const auto& t : tracks) {
    std::vector<int> idx;
    for (const auto& n : o.points) idx.push_back(t.pointIndex(n));
    if (std::find(idx.begin(), idx.end(), -1) != idx.end()) continue;
    for (const auto& f : t.frames) {
      if (!f.found || f.points.size() != t.pointNames.size()) continue;
      bool ok = true;
      for (int i : idx) ok = ok && std::isfinite(f.points[size_t(i)].x) && std::isfinite(f.points[size_t(i)].y);
      if (ok) all.push_back({&f, idx});
    }
  }
  if (all.size() < 30)
    throw DataError("the analysis found " + std::to_string(all.size()) +
                    " frames with every point the head needs; 30 at least (analyse the session first)");
  const size_t step = std::max<size_t>(1, all.size() / size_t(o.maxFrames));
  std::vector<Observation> obs;
  for (size_t k = 0; k < all.size(); k += step) {
    const size_t fi = poses.size();
    poses.push_back(all[k].f->pose);
    for (size_t j = 0; j < all[k].idx.size(); ++j) obs.push_back({fi, j, all[k].f->points[size_t(all[k].idx[j])]});
  }
  return obs;
}

/// Each frame's pose from the current points (POSIT, polished).
void updatePoses(const std::vector<Observation>& obs, const std::vector<glm::dvec3>& pts, const CameraIntrinsics& cam,
                 std::vector<Pose>& poses) {
  std::vector<std::vector<glm::dvec3>> model(poses.size());
  std::vector<std::vector<glm::dvec2>> image(poses.size());
  for (const auto& ob : obs)
    if (ob.used) model[ob.frame].push_back(pts[ob.point]), image[ob.frame].push_back(ob.px);
  for (size_t f = 0; f < poses.size(); ++f)
    if (model[f].size() >= 4) {
      PoseEstimate e = estimatePosePosit(model[f], image[f], cam);
      if (e.converged || e.rmsErrorPx < 10) poses[f] = e.pose;
    }
}

/// Each point by Gauss-Newton over the frames that see it, with its prior.
void updatePoints(const std::vector<Observation>& obs, const std::vector<Pose>& poses, const CameraIntrinsics& cam,
                  const std::vector<glm::dvec3>& prior, const FeatureBundleOptions& o, std::vector<glm::dvec3>& pts) {
  std::vector<glm::dmat4> toCam(poses.size());
  for (size_t f = 0; f < poses.size(); ++f) toCam[f] = poses[f].headToCamera();
  const double wObs = 1.0 / (o.observationPx * o.observationPx), wPrior = 1.0 / (o.priorMm * o.priorMm);
  for (int gn = 0; gn < 3; ++gn) {
    std::vector<Eigen::Matrix3d> h(pts.size(), Eigen::Matrix3d::Zero());
    std::vector<Eigen::Vector3d> g(pts.size(), Eigen::Vector3d::Zero());
    for (const auto& ob : obs) {
      if (!ob.used) continue;
      const glm::dmat4& m = toCam[ob.frame];
      const glm::dvec3 c = glm::dvec3(m * glm::dvec4(pts[ob.point], 1.0));
      if (c.z <= 1) continue;
      const glm::dvec2 px = cam.project(c);
      Eigen::Matrix<double, 2, 3> dp;
      dp << cam.fx / c.z, 0, -cam.fx * c.x / (c.z * c.z), 0, cam.fy / c.z, -cam.fy * c.y / (c.z * c.z);
      Eigen::Matrix3d r;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) r(i, j) = m[j][i];
      const Eigen::Matrix<double, 2, 3> jac = dp * r;
      const Eigen::Vector2d e(px.x - ob.px.x, px.y - ob.px.y);
      h[ob.point] += wObs * jac.transpose() * jac;
      g[ob.point] += wObs * jac.transpose() * e;
    }
    for (size_t j = 0; j < pts.size(); ++j) {
      const Eigen::Vector3d d(pts[j].x - prior[j].x, pts[j].y - prior[j].y, pts[j].z - prior[j].z);
      h[j] += wPrior * Eigen::Matrix3d::Identity();
      g[j] += wPrior * d;
      const Eigen::Vector3d step = h[j].ldlt().solve(-g[j]);
      pts[j] += glm::dvec3(step.x(), step.y(), step.z());
    }
  }
}

/// Left/right pairs made mirror images across x = 0 (their mean shape).
void symmetrize(const std::vector<std::string>& names, std::vector<glm::dvec3>& pts) {
  for (size_t i = 0; i < names.size(); ++i) {
    const auto at = names[i].find("-left");
    if (at == std::string::npos) continue;
    std::string other = names[i];
    other.replace(at, 5, "-right");
    const auto j = size_t(std::find(names.begin(), names.end(), other) - names.begin());
    if (j >= names.size()) continue;
    const glm::dvec3 m((pts[i].x - pts[j].x) / 2, (pts[i].y + pts[j].y) / 2, (pts[i].z + pts[j].z) / 2);
    pts[i] = m, pts[j] = {-m.x, m.y, m.z};
  }
}

/// The points brought onto the prior by a similarity (the gauge the video cannot fix).
void toPriorFrame(const std::vector<glm::dvec3>& prior, std::vector<glm::dvec3>& pts) {
  const int n = int(pts.size());
  Eigen::Matrix3Xd a(3, n), b(3, n);
  for (int i = 0; i < n; ++i) {
    a.col(i) << pts[size_t(i)].x, pts[size_t(i)].y, pts[size_t(i)].z;
    b.col(i) << prior[size_t(i)].x, prior[size_t(i)].y, prior[size_t(i)].z;
  }
  const Eigen::Matrix4d t = Eigen::umeyama(a, b, true);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector4d p(pts[size_t(i)].x, pts[size_t(i)].y, pts[size_t(i)].z, 1.0);
    Eigen::Vector4d q = t * p;
    pts[size_t(i)] = {q.x(), q.y(), q.z()};
  }
}

double rms(const std::vector<Observation>& obs, const std::vector<glm::dvec3>& pts, const std::vector<Pose>& poses,
           const CameraIntrinsics& cam, double cutPx, size_t* outliers, std::vector<Observation>* mark) {
  double sum = 0;
  size_t n = 0, out = 0;
  for (size_t k = 0; k < obs.size(); ++k) {
    const auto& ob = obs[k];
    const glm::dvec2 px = cam.project(poses[ob.frame].toCamera(pts[ob.point]));
    const double e = glm::length(px - ob.px);
    if (mark) (*mark)[k].used = e <= cutPx;
    if (e > cutPx) {
      ++out;
      continue;
    }
    sum += e * e, ++n;
  }
  if (outliers) *outliers = out;
  return n ? std::sqrt(sum / double(n)) : 0.0;
}

}  // namespace

FeatureBundleResult adjustFeaturePoints(const std::vector<FaceTrack>& tracks, const CameraIntrinsics& camera,
                                        const std::vector<glm::dvec3>& prior, const FeatureBundleOptions& o,
                                        ProgressSink* progress) {
  THEAD_ASSERT(o.isValid(), "invalid FeatureBundleOptions");
  THEAD_ASSERT(prior.size() == o.points.size(), "a prior point for every point");
  FeatureBundleResult r;
  r.names = o.points;
  r.prior = prior;
  std::vector<Pose> poses;
  std::vector<Observation> obs = collect(tracks, o, poses);
  r.frames = poses.size();
  r.observations = obs.size();
  std::vector<glm::dvec3> pts = prior;
  updatePoses(obs, pts, camera, poses);
  r.rmsBeforePx = rms(obs, pts, poses, camera, 1e300, nullptr, nullptr);
  double yaw2 = 0, pitch2 = 0;
  for (const auto& p : poses) yaw2 += p.rotationDeg.y * p.rotationDeg.y, pitch2 += p.rotationDeg.x * p.rotationDeg.x;
  r.poseSpreadDeg = std::sqrt((yaw2 + pitch2) / (2.0 * double(poses.size())));
  for (int it = 0; it < o.iterations; ++it) {
    if (progress) {
      if (progress->cancelRequested()) {
        r.cancelled = true;
        break;
      }
      progress->report(double(it) / o.iterations, "adjusting the feature points");
    }
    if (it == 1) rms(obs, pts, poses, camera, o.outlierPx, &r.outliers, &obs);  // after a first pass
    updatePoints(obs, poses, camera, prior, o, pts);
    toPriorFrame(prior, pts);
    if (o.symmetric) symmetrize(o.points, pts);
    updatePoses(obs, pts, camera, poses);
  }
  r.points = pts;
  r.rmsAfterPx = rms(obs, pts, poses, camera, o.outlierPx, nullptr, nullptr);
  if (progress) progress->report(1.0, "feature points adjusted");
  return r;
}

}  // namespace thead::core
