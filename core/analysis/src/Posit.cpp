#include "thead/analysis/Posit.h"

#include <cmath>
#include <complex>

#include <Eigen/Dense>
#include <glm/geometric.hpp>
#include <opencv2/calib3d.hpp>

#include "thead/base/Error.h"

namespace thead::core {
namespace {

using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

struct Candidate {
  Matrix3d rot;  // rows i, j, k: camera-from-object rotation
  Vector3d t0;   // camera position of M0 (units of the model, mm)
  double error = 0;
};

Pose toPose(const Candidate& c, const Vector3d& m0) {
  glm::dmat3 rc;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) rc[k][r] = c.rot(r, k);  // glm is column-major
  Vector3d t = c.t0 - c.rot * m0;
  return Pose::fromCameraRotation(rc, {t.x(), t.y(), t.z()});
}

/// Reprojection error (normalized image units, summed squares) of a candidate.
double error(const Candidate& c, const std::vector<Vector3d>& rel, const VectorXd& x, const VectorXd& y) {
  double e = 0;
  for (size_t i = 0; i < rel.size(); ++i) {
    Vector3d p = c.rot * rel[i] + c.t0;
    if (p.z() <= 0) return 1e30;
    double dx = p.x() / p.z() - x[static_cast<Eigen::Index>(i)], dy = p.y() / p.z() - y[static_cast<Eigen::Index>(i)];
    e += dx * dx + dy * dy;
  }
  return e;
}

/// A pose from the scaled-orthographic vectors I = s i, J = s j (f = 1).
Candidate fromIJ(const Vector3d& I, const Vector3d& J, double x0, double y0) {
  double s1 = I.norm(), s2 = J.norm();
  Candidate c;
  Vector3d i = I / s1, j = J / s2;
  Vector3d k = i.cross(j).normalized();
  j = k.cross(i).normalized();
  c.rot.row(0) = i;
  c.rot.row(1) = j;
  c.rot.row(2) = k;
  double z0 = 2.0 / (s1 + s2);
  c.t0 = {x0 * z0, y0 * z0, z0};
  return c;
}

}  // namespace

bool PositOptions::isValid(std::string* why) const {
  if (maxIterations < 1 || maxIterations > 1000) {
    if (why) *why = "maxIterations must be 1..1000";
    return false;
  }
  if (!(coplanarRatio > 0 && coplanarRatio < 1)) {
    if (why) *why = "coplanarRatio must be in (0, 1)";
    return false;
  }
  return true;
}

std::vector<glm::dvec2> projectPoints(const std::vector<glm::dvec3>& model, const Pose& pose,
                                      const CameraIntrinsics& camera) {
  std::vector<glm::dvec2> out;
  out.reserve(model.size());
  for (const auto& m : model) out.push_back(camera.project(pose.toCamera(m)));
  return out;
}

PoseEstimate estimatePosePosit(const std::vector<glm::dvec3>& model, const std::vector<glm::dvec2>& image,
                               const CameraIntrinsics& camera, const PositOptions& o) {
  std::string why;
  if (!o.isValid(&why)) throw DataError("POSIT options: " + why);
  if (model.size() < 4) throw DataError("POSIT needs at least 4 points, got " + std::to_string(model.size()));
  if (model.size() != image.size())
    throw DataError("POSIT: " + std::to_string(model.size()) + " model points but " + std::to_string(image.size()) +
                    " image points");
  const Eigen::Index n = static_cast<Eigen::Index>(model.size());
  const Vector3d m0(model[0].x, model[0].y, model[0].z);
  std::vector<Vector3d> rel;
  MatrixXd A(n - 1, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    Vector3d m(model[i].x, model[i].y, model[i].z);
    rel.push_back(m - m0);
    if (i > 0) A.row(i - 1) = (m - m0).transpose();
  }
  // Normalized image coordinates (focal length 1).
  VectorXd x(n), y(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    x[i] = (image[i].x - camera.cx) / camera.fx;
    y[i] = (image[i].y - camera.cy) / camera.fy;
  }
  Eigen::JacobiSVD<MatrixXd> svd(A, Eigen::ComputeFullV | Eigen::ComputeThinU);
  const auto sv = svd.singularValues();
  if (sv.size() < 3 || sv[1] < 1e-9 * sv[0]) throw DataError("POSIT: the model points are on a line");
  PoseEstimate out;
  out.coplanar = sv[2] < o.coplanarRatio * sv[0];
  // The pseudo-inverse of A restricted to its significant singular values (rank 2 if coplanar).
  const int rank = out.coplanar ? 2 : 3;
  MatrixXd B = MatrixXd::Zero(3, n - 1);
  for (int k = 0; k < rank; ++k) B += svd.matrixV().col(k) * (1.0 / sv[k]) * svd.matrixU().col(k).transpose();
  const Vector3d u = svd.matrixV().col(2);  // normal of the plane of points (coplanar case)

  auto solve = [&](const VectorXd& eps) {
    VectorXd xs(n - 1), ys(n - 1);
    for (Eigen::Index i = 1; i < n; ++i) {
      xs[i - 1] = x[i] * (1 + eps[i]) - x[0];
      ys[i - 1] = y[i] * (1 + eps[i]) - y[0];
    }
    Vector3d I = B * xs, J = B * ys;
    std::vector<Candidate> cs;
    if (!out.coplanar) {
      cs.push_back(fromIJ(I, J, x[0], y[0]));
    } else {
      // Eq. 2-10: lambda mu = -I0.J0, lambda^2 - mu^2 = J0^2 - I0^2, solved as the square root
      // of a complex number; Eq. 2-11: the two mirror solutions.
      std::complex<double> c = std::sqrt(std::complex<double>(J.squaredNorm() - I.squaredNorm(), -2 * I.dot(J)));
      double lambda = c.real(), mu = c.imag();
      cs.push_back(fromIJ(I + lambda * u, J + mu * u, x[0], y[0]));
      cs.push_back(fromIJ(I - lambda * u, J - mu * u, x[0], y[0]));
    }
    for (auto& cand : cs) cand.error = error(cand, rel, x, y);
    return cs;
  };
  auto epsilonOf = [&](const Candidate& c) {
    VectorXd eps(n);
    for (Eigen::Index i = 0; i < n; ++i) eps[i] = rel[static_cast<size_t>(i)].dot(c.rot.row(2).transpose()) / c.t0.z();
    return eps;
  };

  // Branches: both solutions of the first iteration, each refined on its own.
  std::vector<Candidate> first = solve(VectorXd::Zero(n));
  Candidate best;
  best.error = 1e300;
  int bestIterations = 0;
  bool bestConverged = false;
  for (const Candidate& start : first) {
    Candidate cur = start;
    // The best pose met along the branch: with coplanar points nearly parallel to the image
    // the iteration can drift away from an exact first answer, so the last is not always best.
    Candidate branchBest = start;
    int branchIt = 1;
    VectorXd eps = epsilonOf(cur);
    int it = 1;
    bool converged = false;
    for (; it < o.maxIterations; ++it) {
      std::vector<Candidate> next = solve(eps);
      const Candidate* pick = &next[0];
      for (const auto& c : next)
        if (c.error < pick->error) pick = &c;
      cur = *pick;
      if (cur.error < branchBest.error) branchBest = cur, branchIt = it + 1;
      VectorXd e2 = epsilonOf(cur);
      double change = (e2 - eps).cwiseAbs().maxCoeff();
      eps = e2;
      if (change < o.convergence || branchBest.error < 1e-24) {
        converged = true;
        break;
      }
    }
    if (branchBest.error < best.error)
      best = branchBest, bestIterations = branchIt, bestConverged = converged || branchBest.error < 1e-20;
  }
  if (o.refine) {
    // Polish: Levenberg-Marquardt on the perspective reprojection error from POSIT's answer.
    // POSIT's fixed point is not the least-squares pose when the points are noisy or the model
    // is not the person's: on GRID s1 this halves the median reprojection error.
    std::vector<cv::Point3d> obj;
    std::vector<cv::Point2d> imgN;
    for (Eigen::Index i = 0; i < n; ++i) {
      const Vector3d& r = rel[static_cast<size_t>(i)];
      obj.emplace_back(r.x(), r.y(), r.z());
      imgN.emplace_back(x[i], y[i]);
    }
    cv::Mat R(3, 3, CV_64F), rvec, tvec = (cv::Mat_<double>(3, 1) << best.t0.x(), best.t0.y(), best.t0.z());
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) R.at<double>(r, k) = best.rot(r, k);
    cv::Rodrigues(R, rvec);
    cv::solvePnPRefineLM(obj, imgN, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec,
                         cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 20, 1e-12));
    cv::Rodrigues(rvec, R);
    Candidate polished;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) polished.rot(r, k) = R.at<double>(r, k);
    polished.t0 = {tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)};
    polished.error = error(polished, rel, x, y);
    if (polished.error < best.error) best = polished;
  }
  out.pose = toPose(best, m0);
  out.iterations = bestIterations;
  out.converged = bestConverged;
  // Reprojection error in pixels.
  double e = 0;
  auto proj = projectPoints(model, out.pose, camera);
  for (Eigen::Index i = 0; i < n; ++i) e += glm::dot(proj[i] - image[i], proj[i] - image[i]);
  out.rmsErrorPx = std::sqrt(e / static_cast<double>(n));
  return out;
}

}  // namespace thead::core
