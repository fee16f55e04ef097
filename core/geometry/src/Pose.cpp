#include "thead/geometry/Pose.h"

#include <algorithm>
#include <cmath>

namespace thead::core {
namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;
const glm::dmat3 kFlip(1, 0, 0, 0, -1, 0, 0, 0, -1);  // head axes to camera axes
}  // namespace

glm::dmat3 rotationFromDegrees(const glm::dvec3& deg) {
  const double a = deg.x * kDeg, b = deg.y * kDeg, c = deg.z * kDeg;
  // glm is column-major: glm::dmat3(col0, col1, col2).
  glm::dmat3 rx(1, 0, 0, 0, std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a));
  glm::dmat3 ry(std::cos(b), 0, -std::sin(b), 0, 1, 0, std::sin(b), 0, std::cos(b));
  glm::dmat3 rz(std::cos(c), std::sin(c), 0, -std::sin(c), std::cos(c), 0, 0, 0, 1);
  return rz * ry * rx;
}

glm::dvec3 degreesFromRotation(const glm::dmat3& r) {
  // r[col][row]; for R = Rz Ry Rx: R(2,0) = -sin(b), R(2,1) = cos b sin a, R(2,2) = cos b cos a,
  // R(1,0) = cos b sin c, R(0,0) = cos b cos c.
  const double b = std::asin(std::clamp(-r[0][2], -1.0, 1.0));
  const double a = std::atan2(r[1][2], r[2][2]);
  const double c = std::atan2(r[0][1], r[0][0]);
  return {a / kDeg, b / kDeg, c / kDeg};
}

glm::dmat3 Pose::rotation() const { return rotationFromDegrees(rotationDeg); }

glm::dmat4 Pose::headToCamera() const {
  glm::dmat3 m = kFlip * rotation();
  glm::dmat4 out(m);
  out[3] = glm::dvec4(translationMm, 1.0);
  return out;
}

glm::dvec3 Pose::toCamera(const glm::dvec3& head) const { return kFlip * (rotation() * head) + translationMm; }

Pose Pose::fromCameraRotation(const glm::dmat3& rc, const glm::dvec3& t) {
  Pose p;
  p.rotationDeg = degreesFromRotation(kFlip * rc);
  p.translationMm = t;
  return p;
}

Pose Pose::articulated(const glm::dvec3& rotationDeg, const glm::dvec3& pivotHead, const glm::dvec3& shiftHead,
                       const glm::dvec3& restMm) {
  // X' = R (X - p) + p + s in head axes, then F and the rest position: t = F (p - R p + s) + rest.
  Pose pose;
  pose.rotationDeg = rotationDeg;
  glm::dmat3 r = rotationFromDegrees(rotationDeg);
  pose.translationMm = kFlip * (pivotHead - r * pivotHead + shiftHead) + restMm;
  return pose;
}

Pose articulate(const Pose& rest, const HeadMotion& motion, const glm::dvec3& pivotHead) {
  const glm::dmat3 r0 = rest.rotation(), rm = rotationFromDegrees(motion.rotationDeg);
  Pose pose;
  pose.rotationDeg = degreesFromRotation(r0 * rm);
  pose.translationMm = kFlip * (r0 * (pivotHead - rm * pivotHead + motion.shiftMm)) + rest.translationMm;
  return pose;
}

}  // namespace thead::core
