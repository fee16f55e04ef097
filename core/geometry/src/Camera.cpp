#include "thead/geometry/Camera.h"

#include <cmath>

#include <nlohmann/json.hpp>

#include "thead/base/Error.h"
#include "thead/base/JsonFields.h"
#include "thead/base/Text.h"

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

void writeCalibration(const CameraIntrinsics& c, const std::filesystem::path& path) {
  nlohmann::ordered_json j;
  j["format"] = "thead-camera";
  j["version"] = 1;
  j["width"] = c.width;
  j["height"] = c.height;
  j["fx"] = c.fx;
  j["fy"] = c.fy;
  j["cx"] = c.cx;
  j["cy"] = c.cy;
  writeTextFile(path, j.dump(2) + "\n");
}

CameraIntrinsics readCalibration(const std::filesystem::path& path) {
  try {
    auto j = nlohmann::json::parse(readTextFile(path).utf8);
    CameraIntrinsics c;
    c.width = jsonWhole<int>(j.at("width"));
    c.height = jsonWhole<int>(j.at("height"));
    c.fx = j.at("fx").get<double>();
    c.fy = j.at("fy").get<double>();
    c.cx = j.at("cx").get<double>();
    c.cy = j.at("cy").get<double>();
    std::string why;
    if (!c.isValid(&why)) throw DataError("invalid camera calibration: " + why, ErrorContext::inFile(path));
    return c;
  } catch (const nlohmann::json::exception& e) {
    throw DataError(std::string("malformed camera calibration: ") + e.what(), ErrorContext::inFile(path));
  }
}

}  // namespace thead::core
