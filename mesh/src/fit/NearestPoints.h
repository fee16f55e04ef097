#pragma once
// Nearest-neighbour queries over a fixed set of points (PCL's k-d tree behind a small interface,
// so that PCL's headers stay in NearestPoints.cpp).

#include <memory>
#include <vector>

#include <glm/vec3.hpp>

namespace thead::mesh::detail {

class NearestPoints {
 public:
  explicit NearestPoints(const std::vector<glm::vec3>& points);
  ~NearestPoints();
  NearestPoints(const NearestPoints&) = delete;
  NearestPoints& operator=(const NearestPoints&) = delete;

  /// The index of the point nearest q and its squared distance; -1 if the set is empty.
  int nearest(const glm::vec3& q, float* squaredDistance = nullptr) const;
  /// The k points nearest q (fewer if the set is smaller), nearest first.
  void nearestK(const glm::vec3& q, int k, std::vector<int>& indices, std::vector<float>& squaredDistances) const;
  /// The points within radius of q (any order).
  void withinRadius(const glm::vec3& q, float radius, std::vector<int>& indices,
                    std::vector<float>& squaredDistances) const;
  size_t size() const { return size_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  size_t size_ = 0;
};

/// Unit normals of a point cloud from the principal axes of each point's k nearest neighbours,
/// turned to face away from centre (a head scanned from outside).
std::vector<glm::vec3> estimateNormals(const std::vector<glm::vec3>& points, const NearestPoints& index, int k,
                                       const glm::vec3& centre);

}  // namespace thead::mesh::detail
