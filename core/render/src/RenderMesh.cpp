#include <glm/geometric.hpp>

#include "thead/render/Renderer.h"

namespace thead::core {

RenderMesh RenderMesh::fromPart(const HeadPart& part) {
  RenderMesh m;
  m.positions.reserve(part.vertices.size());
  for (const auto& v : part.vertices) m.positions.emplace_back(v);
  for (const auto& t : part.texcoords) m.texcoords.emplace_back(t);
  for (const auto& f : part.faces)
    for (size_t k = 1; k + 1 < f.size(); ++k)
      m.triangles.push_back(
          {static_cast<unsigned>(f[0]), static_cast<unsigned>(f[k]), static_cast<unsigned>(f[k + 1])});
  m.computeNormals();
  return m;
}

void RenderMesh::computeNormals() {
  normals.assign(positions.size(), glm::vec3(0.0f));
  for (const auto& t : triangles) {
    glm::vec3 n = glm::cross(positions[t.y] - positions[t.x], positions[t.z] - positions[t.x]);
    normals[t.x] += n;
    normals[t.y] += n;
    normals[t.z] += n;
  }
  for (auto& n : normals) {
    float l = glm::length(n);
    n = l > 1e-12f ? n / l : glm::vec3(0, 0, 1);
  }
}

}  // namespace thead::core
