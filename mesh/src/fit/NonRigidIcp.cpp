// Stage 3: optimal-step non-rigid ICP (Amberg, Romdhani, Vetter, CVPR 2007). Each vertex i has
// an affine transform X_i (4x3); for a stiffness alpha the energy
//   alpha^2 |(M (x) G) X|^2  +  |W (D X - U)|^2  +  beta^2 |D_L X - U_L|^2
// (edge differences of the transforms, scan correspondences, landmarks) is minimised exactly by
// one sparse least-squares solve, then the correspondences are found again.
#include <set>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include "FitStages.h"

namespace thead::mesh::detail {
namespace {

/// Weight of an unmatched vertex's pull to its place before the ICP, against a match's 1: enough
/// that vertices far from any scan point cannot drift, little enough not to hold the face back.
constexpr double kStayWeight = 0.1;

struct Correspondences {
  std::vector<glm::dvec3> target;
  std::vector<double> weight;
  size_t matched = 0;
};

/// For each deformed vertex: the scan's nearest point, moved onto that point's tangent plane
/// (point-to-plane), kept when it is near, faces the same way, is not on a hole's border and
/// lies under the vertex rather than beside it.
Correspondences correspond(const std::vector<glm::dvec3>& p, const std::vector<glm::dvec3>& normals,
                           const ScanInHead& scan, const ScanFitOptions& o) {
  Correspondences c;
  c.target.assign(p.size(), glm::dvec3(0.0));
  c.weight.assign(p.size(), 0.0);
  const double maxD2 = o.maxDistanceMm * o.maxDistanceMm;
  const double cosMax = std::cos(o.maxNormalAngleDeg * M_PI / 180.0);
  const double maxSide = 3.0 * scan.spacing + 1.0;
  for (size_t i = 0; i < p.size(); ++i) {
    float d2 = 0;
    int q = scan.index->nearest(glm::vec3(p[i]), &d2);
    if (q < 0 || d2 > maxD2) continue;
    if (!scan.border.empty() && scan.border[size_t(q)]) continue;
    glm::dvec3 n(scan.normals[size_t(q)]);
    if (glm::dot(n, normals[i]) < cosMax) continue;
    glm::dvec3 off = p[i] - glm::dvec3(scan.points[size_t(q)]);
    double along = glm::dot(off, n);
    glm::dvec3 side = off - along * n;
    if (glm::length(side) > maxSide) continue;  // beside the scan: over a hole
    c.target[i] = p[i] - along * n;
    c.weight[i] = 1.0;
    ++c.matched;
  }
  return c;
}

}  // namespace

namespace {

/// A part's vertices welded where they coincide (a closed lip or lid contour has its upper and
/// lower vertices at one place; they must stay so), with the part's edges over the welded ones.
struct Welded {
  std::vector<int> of;               ///< per part vertex, its welded vertex
  std::vector<glm::dvec3> vertices;  ///< welded
  PartTopology topology;             ///< over welded vertices
};

Welded weld(const core::HeadPart& part) {
  Welded w;
  w.of.assign(part.vertices.size(), -1);
  for (size_t i = 0; i < part.vertices.size(); ++i) {
    for (size_t j = 0; j < i && w.of[i] < 0; ++j)
      if (glm::length(part.vertices[i] - part.vertices[j]) < 1e-6) w.of[i] = w.of[j];
    if (w.of[i] < 0) {
      w.of[i] = int(w.vertices.size());
      w.vertices.push_back(part.vertices[i]);
    }
  }
  std::set<std::pair<int, int>> edges;
  for (const auto& e : topologyOf(part).edges) {
    int a = w.of[size_t(e[0])], b = w.of[size_t(e[1])];
    if (a != b) edges.insert({std::min(a, b), std::max(a, b)});
  }
  for (auto [a, b] : edges) w.topology.edges.push_back({a, b});
  for (const auto& t : topologyOf(part).triangles) {
    std::array<int, 3> x{w.of[size_t(t[0])], w.of[size_t(t[1])], w.of[size_t(t[2])]};
    if (x[0] != x[1] && x[1] != x[2] && x[0] != x[2]) w.topology.triangles.push_back(x);
  }
  return w;
}

}  // namespace

size_t refinePart(core::HeadPart& part, const ScanInHead& scan, const std::vector<VertexTarget>& landmarkTargets,
                  const ScanFitOptions& o, double maxNonPlanarity, core::ProgressSink* progress, double from,
                  double to) {
  if (part.vertices.empty()) return 0;
  const Welded w = weld(part);
  const int n = int(w.vertices.size());
  const PartTopology& topo = w.topology;
  std::vector<VertexTarget> landmarks;
  for (const auto& l : landmarkTargets) landmarks.push_back({w.of[size_t(l.vertex)], l.target});
  // The template in normalised coordinates (centred, about unit size) so that the stiffness of
  // the linear and the translational parts of each transform weigh alike (Amberg's gamma = 1).
  glm::dvec3 centre(0.0);
  for (const auto& v : w.vertices) centre += v;
  centre /= double(n);
  double size = 0;
  for (const auto& v : w.vertices) size = std::max(size, glm::length(v - centre));
  size = std::max(size, 1.0);
  std::vector<glm::dvec3> v(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) v[size_t(i)] = (w.vertices[size_t(i)] - centre) / size;

  using Triplet = Eigen::Triplet<double>;
  const int unknowns = 4 * n;
  Eigen::MatrixXd x = Eigen::MatrixXd::Zero(unknowns, 3);
  for (int i = 0; i < n; ++i) x.block<3, 3>(4 * i, 0).setIdentity();
  std::vector<glm::dvec3> deformed = w.vertices;
  size_t matched = 0;
  const int steps = int(o.stiffness.size()) * o.iterationsPerStiffness;
  int step = 0;
  core::HeadPart trial = part;
  auto expand = [&](const std::vector<glm::dvec3>& welded) {
    for (size_t i = 0; i < trial.vertices.size(); ++i) trial.vertices[i] = welded[size_t(w.of[i])];
  };
  for (double alpha : o.stiffness) {
    const std::vector<glm::dvec3> lastDeformed = deformed;
    const size_t lastMatched = matched;
    for (int it = 0; it < o.iterationsPerStiffness; ++it, ++step) {
      if (progress) {
        if (progress->cancelRequested()) return matched;
        progress->report(from + (to - from) * step / std::max(1, steps), "refining the fit (non-rigid ICP)");
      }
      const auto normals = vertexNormals(deformed, topo);
      Correspondences c = correspond(deformed, normals, scan, o);
      matched = c.matched;
      std::vector<Triplet> t;
      std::vector<Eigen::RowVector3d> rhs;
      int row = 0;
      for (const auto& e : topo.edges) {  // stiffness: alpha (X_a - X_b), G = I
        for (int k = 0; k < 4; ++k) {
          t.emplace_back(row, 4 * e[0] + k, alpha);
          t.emplace_back(row, 4 * e[1] + k, -alpha);
          rhs.push_back(Eigen::RowVector3d::Zero());
          ++row;
        }
      }
      auto pointRow = [&](int i, double wt, const glm::dvec3& target) {
        const glm::dvec3& p = v[size_t(i)];
        t.emplace_back(row, 4 * i + 0, wt * p.x);
        t.emplace_back(row, 4 * i + 1, wt * p.y);
        t.emplace_back(row, 4 * i + 2, wt * p.z);
        t.emplace_back(row, 4 * i + 3, wt);
        glm::dvec3 u = (target - centre) / size;
        rhs.push_back(Eigen::RowVector3d(wt * u.x, wt * u.y, wt * u.z));
        ++row;
      };
      for (int i = 0; i < n; ++i) {
        if (c.weight[size_t(i)] > 0)
          pointRow(i, c.weight[size_t(i)], c.target[size_t(i)]);
        else  // no scan here (the back of the head, a hole): stay where the interpolation put it
          pointRow(i, kStayWeight, w.vertices[size_t(i)]);
      }
      for (const auto& l : landmarks) pointRow(l.vertex, o.landmarkWeight, l.target);
      // A faint pull towards the last transforms keeps a part with no matches solvable.
      const double eps = 1e-4;
      for (int i = 0; i < unknowns; ++i) {
        t.emplace_back(row, i, eps);
        rhs.push_back(eps * x.row(i));
        ++row;
      }
      Eigen::SparseMatrix<double> a(row, unknowns);
      a.setFromTriplets(t.begin(), t.end());
      Eigen::MatrixXd b(row, 3);
      for (int r = 0; r < row; ++r) b.row(r) = rhs[size_t(r)];
      Eigen::SparseMatrix<double> ata = a.transpose() * a;
      Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(ata);
      if (solver.info() != Eigen::Success) return matched;
      Eigen::MatrixXd next = solver.solve(a.transpose() * b);
      if (solver.info() != Eigen::Success) return matched;
      x = next;
      for (int i = 0; i < n; ++i) {
        const glm::dvec3& p = v[size_t(i)];
        Eigen::RowVector3d q = Eigen::RowVector4d(p.x, p.y, p.z, 1.0) * x.block<4, 3>(4 * i, 0);
        deformed[size_t(i)] = centre + size * glm::dvec3(q(0), q(1), q(2));
      }
    }
    expand(deformed);
    if (maxNonPlanarity > 0 && trial.maxQuadNonPlanarity() > maxNonPlanarity) {
      deformed = lastDeformed, matched = lastMatched;
      break;
    }
  }
  expand(deformed);
  part.vertices = trial.vertices;
  return matched;
}

std::vector<float> residualsToScan(const core::HeadPart& part, const ScanInHead& scan, double maxDistanceMm) {
  std::vector<float> r(part.vertices.size(), -1.0f);
  for (size_t i = 0; i < part.vertices.size(); ++i) {
    float d2 = 0;
    int q = scan.index->nearest(glm::vec3(part.vertices[i]), &d2);
    if (q < 0 || d2 > maxDistanceMm * maxDistanceMm) continue;
    if (!scan.border.empty() && scan.border[size_t(q)]) continue;
    glm::dvec3 off = part.vertices[i] - glm::dvec3(scan.points[size_t(q)]);
    double along = std::abs(glm::dot(off, glm::dvec3(scan.normals[size_t(q)])));
    double side =
        glm::length(off - glm::dot(off, glm::dvec3(scan.normals[size_t(q)])) * glm::dvec3(scan.normals[size_t(q)]));
    if (side > 3.0 * scan.spacing + 1.0) continue;
    r[i] = float(along);
  }
  return r;
}

}  // namespace thead::mesh::detail
