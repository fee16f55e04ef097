// The only translation unit of the fitter that includes PCL (its headers are slow to compile).
#include "NearestPoints.h"

#include <Eigen/Eigenvalues>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

namespace thead::mesh::detail {

struct NearestPoints::Impl {
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
};

NearestPoints::NearestPoints(const std::vector<glm::vec3>& points)
    : impl_(std::make_unique<Impl>()), size_(points.size()) {
  if (points.empty()) return;
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->reserve(points.size());
  for (const auto& p : points) cloud->push_back(pcl::PointXYZ(p.x, p.y, p.z));
  impl_->tree.setSortedResults(true);
  impl_->tree.setInputCloud(cloud);
}

NearestPoints::~NearestPoints() = default;

int NearestPoints::nearest(const glm::vec3& q, float* squaredDistance) const {
  if (size_ == 0) return -1;
  std::vector<int> i(1);
  std::vector<float> d(1);
  if (impl_->tree.nearestKSearch(pcl::PointXYZ(q.x, q.y, q.z), 1, i, d) < 1) return -1;
  if (squaredDistance) *squaredDistance = d[0];
  return i[0];
}

void NearestPoints::nearestK(const glm::vec3& q, int k, std::vector<int>& indices, std::vector<float>& d) const {
  indices.clear(), d.clear();
  if (size_ == 0 || k <= 0) return;
  impl_->tree.nearestKSearch(pcl::PointXYZ(q.x, q.y, q.z), k, indices, d);
}

void NearestPoints::withinRadius(const glm::vec3& q, float radius, std::vector<int>& indices,
                                 std::vector<float>& d) const {
  indices.clear(), d.clear();
  if (size_ == 0 || radius <= 0) return;
  impl_->tree.radiusSearch(pcl::PointXYZ(q.x, q.y, q.z), radius, indices, d);
}

std::vector<glm::vec3> estimateNormals(const std::vector<glm::vec3>& points, const NearestPoints& index, int k,
                                       const glm::vec3& centre) {
  std::vector<glm::vec3> normals(points.size(), glm::vec3(0.0f));
  std::vector<int> nb;
  std::vector<float> d;
  for (size_t i = 0; i < points.size(); ++i) {
    index.nearestK(points[i], k, nb, d);
    if (nb.size() < 3) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int j : nb) mean += Eigen::Vector3d(points[j].x, points[j].y, points[j].z);
    mean /= double(nb.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (int j : nb) {
      Eigen::Vector3d e = Eigen::Vector3d(points[j].x, points[j].y, points[j].z) - mean;
      cov += e * e.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    Eigen::Vector3d n = eig.eigenvectors().col(0);
    glm::vec3 g(n.x(), n.y(), n.z());
    const glm::vec3 out = points[i] - centre;
    if (g.x * out.x + g.y * out.y + g.z * out.z < 0) g = -g;
    normals[i] = g;
  }
  return normals;
}

}  // namespace thead::mesh::detail
