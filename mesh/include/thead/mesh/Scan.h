#pragma once
// A 3D scan of a talent: a point cloud, or a mesh when the scanner's software triangulated it,
// with what the file had per point (normals, colours, texture coordinates). Positions are in
// millimetres once read (readScan converts the file's units).

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace thead::mesh {

/// Lengths a scan file can be in.
enum class LengthUnit { Millimetre, Centimetre, Metre, Inch };

/// "mm", "cm", "m", "in".
std::string unitName(LengthUnit u);
/// Millimetres in one unit (1, 10, 1000, 25.4).
double millimetresPer(LengthUnit u);
/// Parses "mm", "cm", "m", "in" (also "millimetres", "meters", "inch"...); nullopt if unknown.
std::optional<LengthUnit> parseUnit(const std::string& text);

struct Scan {
  std::vector<glm::vec3> points;                   ///< mm (after readScan)
  std::vector<glm::vec3> normals;                  ///< empty, or one unit vector per point
  std::vector<std::array<uint8_t, 3>> colours;     ///< empty, or one RGB per point
  std::vector<glm::vec2> texcoords;                ///< empty, or one per point, v up
  std::vector<std::array<uint32_t, 3>> triangles;  ///< empty for a point cloud
  std::filesystem::path texture;                   ///< the texture image beside the file, if any

  bool isMesh() const { return !triangles.empty(); }
  /// The first broken invariant (attribute counts, an index past the points, a point not
  /// finite); nullopt if none.
  std::optional<std::string> problem() const;
  /// Axis-aligned bounds (min, max); zero for an empty scan.
  std::array<glm::vec3, 2> bounds() const;
  /// Per-point normals from the triangles (area-weighted); points no triangle uses get (0,0,0).
  std::vector<glm::vec3> vertexNormals() const;
};

}  // namespace thead::mesh
