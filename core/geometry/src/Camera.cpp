#include "thead/geometry/Camera.h"

#include <cmath>

namespace thead::core {

CameraIntrinsics CameraIntrinsics::withFieldOfView(int width, int height, double fovDeg) {
  CameraIntrinsics c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 0.5 * width / std::tan(0.5 * fovDeg * 3.14159265358979323846 / 180.0);
  c.cx = 0.5 * width - 0.5;
  c.cy = 0.5 * height - 0.5;
  return c;
}

CameraIntrinsics CameraIntrinsics::talentDefault(int width, int height) { return withFieldOfView(width, height, 26.0); }

bool CameraIntrinsics::isValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (width < 16 || height < 16 || width > 8192 || height > 8192) return fail("image size must be 16..8192 pixels");
  if (!(fx > 0) || !(fy > 0)) return fail("focal lengths must be positive");
  if (!std::isfinite(cx) || !std::isfinite(cy)) return fail("principal point must be finite");
  return true;
}

}  // namespace thead::core
