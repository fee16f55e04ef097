// Stage 2 (thesis §4.1.1): the pairs' displacements interpolated in cylindrical coordinates.
#include <Eigen/Dense>

#include "FitStages.h"

namespace thead::mesh::detail {
namespace {
/// Ridge added to the interpolation's kernel matrix (its diagonal is 1).
constexpr double kSmoothing = 0.01;
}  // namespace

void warpCylindrically(core::HeadModel& model, const std::vector<glm::dvec3>& at, const std::vector<glm::dvec3>& to,
                       double widthMm, double maxNonPlanarity) {
  const HeadCylinder cyl = HeadCylinder::of(model);
  const int n = int(at.size());
  // Each displacement in the radial, tangential and vertical components of its place.
  Eigen::MatrixXd c(n, 3), k(n, n);
  for (int i = 0; i < n; ++i) {
    glm::dvec3 r, t;
    cyl.frame(at[i], r, t);
    glm::dvec3 d = to[i] - at[i];
    c(i, 0) = glm::dot(d, r), c(i, 1) = glm::dot(d, t), c(i, 2) = d.y;
  }
  const double s2 = 2 * widthMm * widthMm;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) k(i, j) = std::exp(-cyl.squaredDistance(at[i], at[j]) / s2);
  // Pairs closer than the functions' width make the exact interpolation ill-conditioned (large
  // weights of opposite signs that cancel at the pairs and not between them); a ridge of
  // kSmoothing keeps the weights bounded, and no displacement exceeds the largest pair's.
  k.diagonal().array() += kSmoothing;
  Eigen::MatrixXd w = k.ldlt().solve(c);
  double largest = 0;
  for (int i = 0; i < n; ++i) largest = std::max(largest, c.row(i).norm());
  auto displacement = [&](const glm::dvec3& p) {
    Eigen::RowVector3d v = Eigen::RowVector3d::Zero();
    for (int i = 0; i < n; ++i) v += std::exp(-cyl.squaredDistance(p, at[i]) / s2) * w.row(i);
    if (v.norm() > largest) v *= largest / v.norm();
    glm::dvec3 r, t;
    cyl.frame(p, r, t);
    return v(0) * r + v(1) * t + glm::dvec3(0, v(2), 0);
  };
  // Globes and teeth move with their parent part's mean displacement, rigidly.
  std::map<std::string, glm::dvec3> meanShift;
  for (auto& part : model.parts) {
    if (!isSkinPart(part.name)) continue;
    const std::vector<glm::dvec3> before = part.vertices;
    glm::dvec3 sum(0.0);
    for (auto& v : part.vertices) {
      glm::dvec3 d = displacement(v);
      v += d;
      sum += d;
    }
    if (part.grid && part.maxQuadNonPlanarity() > maxNonPlanarity) {
      // The field's least-squares affine map over the part: [v 1] A = v'.
      const int m = int(before.size());
      Eigen::MatrixXd p(m, 4), q(m, 3);
      for (int i = 0; i < m; ++i) {
        p.row(i) << before[size_t(i)].x, before[size_t(i)].y, before[size_t(i)].z, 1.0;
        q.row(i) << part.vertices[size_t(i)].x, part.vertices[size_t(i)].y, part.vertices[size_t(i)].z;
      }
      Eigen::MatrixXd a = p.colPivHouseholderQr().solve(q);
      Eigen::MatrixXd r = p * a;
      // As much of the field beyond its affine part as keeps the quads flat enough (bisection).
      const std::vector<glm::dvec3> field = part.vertices;
      auto blend = [&](double t) {
        for (int i = 0; i < m; ++i) {
          glm::dvec3 affine(r(i, 0), r(i, 1), r(i, 2));
          part.vertices[size_t(i)] = affine + t * (field[size_t(i)] - affine);
        }
      };
      double lo = 0, hi = 1;
      for (int step = 0; step < 8; ++step) {
        const double mid = (lo + hi) / 2;
        blend(mid);
        (part.maxQuadNonPlanarity() > maxNonPlanarity ? hi : lo) = mid;
      }
      blend(lo);
    }
    meanShift[part.name] = part.vertices.empty() ? glm::dvec3(0.0) : sum / double(part.vertices.size());
  }
  for (auto& part : model.parts) {
    if (isSkinPart(part.name)) continue;
    glm::dvec3 d = meanShift.count(part.parent) ? meanShift[part.parent] : glm::dvec3(0.0);
    for (auto& v : part.vertices) v += d;
  }
}

}  // namespace thead::mesh::detail
