#pragma once
// Pinhole camera intrinsics (thesis §2.6.3, Eq. 2-15..2-17): image size, focal lengths and
// principal point in pixels. Pixel coordinates are OpenCV's: (0, 0) is the centre of the
// top-left pixel, x right, y down.

#include <filesystem>
#include <optional>
#include <string>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace thead::core {

struct CameraIntrinsics {
  int width = 640;    ///< pixels
  int height = 480;   ///< pixels
  double fx = 1400;   ///< focal length in pixels along x (focal length / pixel pitch)
  double fy = 1400;   ///< along y
  double cx = 319.5;  ///< principal point, pixels
  double cy = 239.5;

  /// A camera of that size with the principal point at the image centre and a focal length
  /// giving the horizontal field of view fovDeg.
  static CameraIntrinsics withFieldOfView(int width, int height, double fovDeg);
  /// The default for a talent recording: a head of ~150 mm across filling ~40% of the width
  /// at 800 mm (a 26-degree horizontal field of view), whatever the size.
  static CameraIntrinsics talentDefault(int width, int height);

  /// Projects a camera-frame point (mm, z > 0) to pixels.
  glm::dvec2 project(const glm::dvec3& camera) const {
    return {fx * camera.x / camera.z + cx, fy * camera.y / camera.z + cy};
  }
  /// Pixels per millimetre at depth z (mm): the scale of thesis Eq. 2-16.
  double pixelsPerMm(double depthMm) const { return fx / depthMm; }

  bool isValid(std::string* why = nullptr) const;
};

/// Writes / reads a camera calibration file (JSON: format "thead-camera", width, height, fx, fy,
/// cx, cy in pixels). Writing is atomic; both throw IoError when the file can't be written or
/// read, reading DataError (naming the file) when it is malformed or the camera invalid.
void writeCalibration(const CameraIntrinsics& camera, const std::filesystem::path& path);
CameraIntrinsics readCalibration(const std::filesystem::path& path);

}  // namespace thead::core
