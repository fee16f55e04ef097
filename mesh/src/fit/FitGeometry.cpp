#include "FitGeometry.h"

#include <algorithm>
#include <cmath>
#include <set>

namespace thead::mesh::detail {

bool isSkinPart(const std::string& n) {
  return n == core::parts::kBase || n == core::parts::kMouth || n == core::parts::kEyeLeft ||
         n == core::parts::kEyeRight;
}

PartTopology topologyOf(const core::HeadPart& part) {
  PartTopology t;
  std::set<std::pair<int, int>> edges;
  for (const auto& f : part.faces) {
    for (size_t k = 0; k < f.size(); ++k) {
      int a = f[k], b = f[(k + 1) % f.size()];
      if (a != b) edges.insert({std::min(a, b), std::max(a, b)});
    }
    for (size_t k = 1; k + 1 < f.size(); ++k) t.triangles.push_back({f[0], f[k], f[k + 1]});
  }
  for (auto [a, b] : edges) t.edges.push_back({a, b});
  return t;
}

std::vector<glm::dvec3> vertexNormals(const std::vector<glm::dvec3>& v, const PartTopology& topology) {
  std::vector<glm::dvec3> n(v.size(), glm::dvec3(0.0));
  for (const auto& t : topology.triangles) {
    glm::dvec3 c = glm::cross(v[t[1]] - v[t[0]], v[t[2]] - v[t[0]]);
    for (int k : t) n[k] += c;
  }
  for (auto& x : n) {
    double l = glm::length(x);
    x = l > 0 ? x / l : glm::dvec3(0.0);
  }
  return n;
}

HeadCylinder HeadCylinder::of(const core::HeadModel& model) {
  HeadCylinder c;
  const core::HeadPart* base = model.part(core::parts::kBase);
  if (!base || base->vertices.empty()) return c;
  double lo = base->vertices[0].z, hi = lo;
  for (const auto& v : base->vertices) lo = std::min(lo, v.z), hi = std::max(hi, v.z);
  c.centreZ = (lo + hi) / 2;
  double sum = 0;
  for (const auto& v : base->vertices) sum += std::hypot(v.x, v.z - c.centreZ);
  c.radius = std::max(1.0, sum / double(base->vertices.size()));
  return c;
}

double HeadCylinder::squaredDistance(const glm::dvec3& a, const glm::dvec3& b) const {
  double d = angle(a) - angle(b);
  while (d > M_PI) d -= 2 * M_PI;
  while (d < -M_PI) d += 2 * M_PI;
  double s = d * radius, y = a.y - b.y;
  return s * s + y * y;
}

void HeadCylinder::frame(const glm::dvec3& p, glm::dvec3& radial, glm::dvec3& tangential) const {
  double t = angle(p);
  radial = {std::sin(t), 0, std::cos(t)};
  tangential = {std::cos(t), 0, -std::sin(t)};
}

glm::dvec3 closestOnTriangle(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  // Ericson, Real-Time Collision Detection, 5.1.5: by the Voronoi regions of the triangle.
  glm::dvec3 ab = b - a, ac = c - a, ap = p - a;
  double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  glm::dvec3 bp = p - b;
  double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  glm::dvec3 cp = p - c;
  double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

}  // namespace thead::mesh::detail
