// Point clouds through PCL (the only translation unit that includes PCL headers).
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/mesh/MeshIo.h"

namespace thead::mesh {
namespace {
using core::DataError;
using core::ErrorContext;
using core::IoError;
}  // namespace

PointCloud readPointCloud(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) throw IoError("point cloud file not found", ErrorContext::inFile(path));
  pcl::PointCloud<pcl::PointXYZ> cloud;
  std::string ext = core::toLowerAscii(path.extension().string());
  int rc = -1;
  if (ext == ".pcd")
    rc = pcl::io::loadPCDFile(path.string(), cloud);
  else if (ext == ".ply")
    rc = pcl::io::loadPLYFile(path.string(), cloud);
  else
    throw DataError("point clouds are read from .ply or .pcd files", ErrorContext::inFile(path));
  if (rc < 0) throw DataError("cannot read a point cloud from this file", ErrorContext::inFile(path));
  PointCloud out;
  out.points.reserve(cloud.size());
  for (const auto& p : cloud) out.points.emplace_back(p.x, p.y, p.z);
  return out;
}

void writePointCloud(const PointCloud& in, const std::filesystem::path& path) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  cloud.reserve(in.points.size());
  for (const auto& p : in.points) cloud.push_back(pcl::PointXYZ(p.x, p.y, p.z));
  std::string ext = core::toLowerAscii(path.extension().string());
  int rc = -1;
  if (ext == ".pcd")
    rc = pcl::io::savePCDFileBinary(path.string(), cloud);
  else if (ext == ".ply")
    rc = pcl::io::savePLYFileBinary(path.string(), cloud);
  else
    throw DataError("point clouds are written as .ply or .pcd files", ErrorContext::inFile(path));
  if (rc < 0) throw IoError("cannot write point cloud", ErrorContext::inFile(path));
}

}  // namespace thead::mesh
