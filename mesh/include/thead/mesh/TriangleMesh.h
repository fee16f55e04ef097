#pragma once
// Plain geometry value types of the mesh layer. Units are those of the file (millimetres for
// the head model and scans). OpenMesh and PCL stay inside mesh/src.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace thead::mesh {

/// An indexed triangle mesh with optional per-vertex texture coordinates.
struct TriangleMesh {
  std::vector<glm::vec3> vertices;
  std::vector<std::array<uint32_t, 3>> triangles;  ///< indices into vertices, counter-clockwise
  std::vector<glm::vec2> texcoords;                ///< empty, or one per vertex

  /// Describes the first broken invariant (index out of range, texcoord count); nullopt if valid.
  std::optional<std::string> problem() const;
  /// Axis-aligned bounds (min, max); zero for an empty mesh.
  std::array<glm::vec3, 2> bounds() const;
  /// Total surface area (square units of the file).
  double area() const;
};

/// A point cloud (a laser scan), positions only.
struct PointCloud {
  std::vector<glm::vec3> points;
};

}  // namespace thead::mesh
