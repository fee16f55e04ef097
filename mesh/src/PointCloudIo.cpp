// Point clouds through the scan readers (any scan format), written as binary PLY or PCD.
#include <fstream>

#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/mesh/MeshIo.h"
#include "thead/mesh/ScanIo.h"

namespace thead::mesh {

PointCloud readPointCloud(const std::filesystem::path& path) {
  ScanReadOptions o;
  o.units = LengthUnit::Millimetre;  // positions as the file has them
  PointCloud out;
  out.points = readScan(path, o).scan.points;
  return out;
}

void writePointCloud(const PointCloud& in, const std::filesystem::path& path) {
  std::string ext = core::toLowerAscii(path.extension().string());
  if (ext == ".ply") {
    Scan s;
    s.points = in.points;
    writeScan(s, path);
    return;
  }
  if (ext != ".pcd")
    throw core::IoError("point clouds are written as .ply or .pcd files", core::ErrorContext::inFile(path));
  std::ofstream o(path, std::ios::binary);
  o << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
    << "WIDTH " << in.points.size() << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << in.points.size()
    << "\nDATA binary\n";
  for (const auto& p : in.points) o.write(reinterpret_cast<const char*>(&p.x), 3 * sizeof(float));
  o.flush();
  if (!o) throw core::IoError("cannot write point cloud", core::ErrorContext::inFile(path));
}

}  // namespace thead::mesh
