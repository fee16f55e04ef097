// Distances from points to the model's skin surface: the k nearest triangle centroids of each
// point, then the exact distance to each of those triangles.
#include <algorithm>

#include "FitGeometry.h"
#include "NearestPoints.h"
#include "thead/mesh/ScanFit.h"

namespace thead::mesh {

SurfaceDistance distanceToSurface(const std::vector<glm::vec3>& points, const core::HeadModel& model) {
  struct Tri {
    glm::dvec3 a, b, c;
  };
  std::vector<Tri> tris;
  std::vector<glm::vec3> centroids;
  for (const auto& part : model.parts) {
    if (!detail::isSkinPart(part.name)) continue;
    for (const auto& t : detail::topologyOf(part).triangles) {
      Tri x{part.vertices[size_t(t[0])], part.vertices[size_t(t[1])], part.vertices[size_t(t[2])]};
      tris.push_back(x);
      centroids.emplace_back((x.a + x.b + x.c) / 3.0);
    }
  }
  SurfaceDistance s;
  if (tris.empty() || points.empty()) return s;
  detail::NearestPoints index(centroids);
  std::vector<double> d(points.size());
  std::vector<int> nb;
  std::vector<float> d2;
  for (size_t i = 0; i < points.size(); ++i) {
    index.nearestK(points[i], 12, nb, d2);
    double best = 1e300;
    const glm::dvec3 p(points[i]);
    for (int k : nb) {
      const Tri& t = tris[size_t(k)];
      best = std::min(best, glm::length(p - detail::closestOnTriangle(p, t.a, t.b, t.c)));
    }
    d[i] = best;
  }
  s.points = d.size();
  double sum = 0;
  for (double x : d) sum += x;
  s.mean = sum / double(d.size());
  std::sort(d.begin(), d.end());
  s.median = d[d.size() / 2];
  s.p95 = d[std::min(d.size() - 1, size_t(0.95 * double(d.size())))];
  s.max = d.back();
  return s;
}

}  // namespace thead::mesh
