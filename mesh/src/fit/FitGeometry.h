#pragma once
// Geometry shared by the fitter's stages (internal to mesh/): the skin parts as triangle sets
// with edges and normals, the cylinder about the head's vertical axis, closest points on
// triangles.

#include <array>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "thead/model/HeadModel.h"

namespace thead::mesh::detail {

/// The parts whose surface a scan sees: fitted non-rigidly. Globes and teeth move rigidly.
bool isSkinPart(const std::string& name);

/// One part's connectivity: unique edges and triangles (its polygons fanned).
struct PartTopology {
  std::vector<std::array<int, 2>> edges;
  std::vector<std::array<int, 3>> triangles;
};
PartTopology topologyOf(const core::HeadPart& part);

/// Area-weighted vertex normals of a part (outward: polygons are counter-clockwise from outside).
std::vector<glm::dvec3> vertexNormals(const std::vector<glm::dvec3>& vertices, const PartTopology& topology);

/// The cylinder about the head's vertical axis (x = 0, z = centreZ), unrolled at radius.
struct HeadCylinder {
  double centreZ = 0;
  double radius = 70;
  static HeadCylinder of(const core::HeadModel& model);
  double angle(const glm::dvec3& p) const { return std::atan2(p.x, p.z - centreZ); }
  /// Squared distance on the unrolled cylinder (arc length at radius, height), mm^2.
  double squaredDistance(const glm::dvec3& a, const glm::dvec3& b) const;
  /// The radial, tangential and vertical unit vectors at p.
  void frame(const glm::dvec3& p, glm::dvec3& radial, glm::dvec3& tangential) const;
};

/// The base's vertex at the nose tip (the fitter's nose-tip point). Throws core::DataError.
int noseTipVertex(const core::HeadModel& model);

/// The point of triangle (a, b, c) closest to p.
glm::dvec3 closestOnTriangle(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c);

}  // namespace thead::mesh::detail
