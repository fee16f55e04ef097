#pragma once
// Reading and writing meshes in the formats that 3D tools open: OBJ, PLY, OFF (by
// extension), and point clouds (read from any scan format, ScanIo.h; written as PLY or PCD).

#include <filesystem>

#include "thead/mesh/TriangleMesh.h"

namespace thead::mesh {

/// Reads a mesh (any scan format with faces: OBJ, PLY, OFF, STL, VTK); polygons are split into
/// triangles, positions as the file has them. Throws core::IoError when the file can't be read,
/// core::DataError when it holds no valid mesh.
TriangleMesh readMesh(const std::filesystem::path& path);
/// Writes a mesh (format by extension; texture coordinates kept where the format has them).
void writeMesh(const TriangleMesh& mesh, const std::filesystem::path& path);

/// Reads the points of any scan file (ScanIo.h's readers), positions as the file has them (no unit
/// conversion). Throws core::IoError / core::DataError.
PointCloud readPointCloud(const std::filesystem::path& path);
/// Writes a point cloud as binary .ply or .pcd (by extension).
void writePointCloud(const PointCloud& cloud, const std::filesystem::path& path);

}  // namespace thead::mesh
