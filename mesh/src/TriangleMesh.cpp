#include "thead/mesh/TriangleMesh.h"

#include <glm/geometric.hpp>

namespace thead::mesh {

std::optional<std::string> TriangleMesh::problem() const {
  for (size_t i = 0; i < triangles.size(); ++i)
    for (uint32_t v : triangles[i])
      if (v >= vertices.size())
        return "triangle " + std::to_string(i) + " uses vertex " + std::to_string(v) + " of " +
               std::to_string(vertices.size());
  if (!texcoords.empty() && texcoords.size() != vertices.size())
    return "texture coordinates: " + std::to_string(texcoords.size()) + " for " + std::to_string(vertices.size()) +
           " vertices";
  return std::nullopt;
}

std::array<glm::vec3, 2> TriangleMesh::bounds() const {
  if (vertices.empty()) return {glm::vec3(0.0f), glm::vec3(0.0f)};
  glm::vec3 lo = vertices.front(), hi = vertices.front();
  for (const auto& v : vertices) {
    lo = glm::min(lo, v);
    hi = glm::max(hi, v);
  }
  return {lo, hi};
}

double TriangleMesh::area() const {
  double a = 0;
  for (const auto& t : triangles)
    a += 0.5 * glm::length(glm::cross(vertices[t[1]] - vertices[t[0]], vertices[t[2]] - vertices[t[0]]));
  return a;
}

}  // namespace thead::mesh
