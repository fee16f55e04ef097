#pragma once
// A rigid head pose: where the head frame is relative to the camera.
//
// Frames. The head (model) frame is in millimetres, x towards the talent's left (the viewer's
// right), y up, z out of the face towards the viewer, as mesh tools expect. The camera frame is
// OpenCV's: x right, y down, z forward along the optical axis. A head looking straight into the
// camera has zero angles; the fixed axis change F = diag(1, -1, -1) turns head axes into camera
// axes.
//
// A pose maps a head point X to the camera frame as  Xc = F * R * X + t  with
// R = Rz(rz) * Ry(ry) * Rx(rx) (rx: nod, positive the head bows forward, chin down; ry: turn, positive towards the
// talent's left; rz: tilt), angles in degrees, t in millimetres (the camera-frame position of the
// head frame's origin). This is the pose matrix of thesis Eq. 2-13 with the axes spelled out.

#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

namespace thead::core {

struct Pose {
  glm::dvec3 rotationDeg{0.0};    ///< rx, ry, rz in degrees (see above)
  glm::dvec3 translationMm{0.0};  ///< camera-frame position of the head origin, mm

  /// R = Rz * Ry * Rx, in head axes.
  glm::dmat3 rotation() const;
  /// The 4x4 map from head coordinates (mm) to camera coordinates (mm): F * R, then t.
  glm::dmat4 headToCamera() const;
  /// Head point to camera frame.
  glm::dvec3 toCamera(const glm::dvec3& head) const;

  /// A pose from a rotation about a pivot (head frame) followed by a shift of the head in head
  /// axes, seen from a camera where the unrotated head origin sits at restMm (camera frame):
  /// the articulation of thesis Fig. 3.19 (rotation at the base of the skull, translation at
  /// the shoulders).
  /// The pose of a camera-frame rotation (Xc = Rc X + t, as PnP solvers return it): R = F Rc.
  static Pose fromCameraRotation(const glm::dmat3& cameraRotation, const glm::dvec3& translationMm);

  static Pose articulated(const glm::dvec3& rotationDeg, const glm::dvec3& pivotHead, const glm::dvec3& shiftHead,
                          const glm::dvec3& restMm);
};

/// Head articulation of thesis Fig. 3.19: rotation at the base of the skull, the head-neck
/// shifted over the shoulders -- a motion relative to a rest pose.
struct HeadMotion {
  glm::dvec3 rotationDeg{0.0};  ///< rx (nod, positive chin down), ry (turn), rz (tilt)
  glm::dvec3 shiftMm{0.0};      ///< head frame
};

/// A rest pose moved by a head motion: X' = R0 (Rm (X - p) + p + s) seen through the rest pose
/// (rotation R0, translation t0), p the pivot (the base of the skull) in head coordinates.
Pose articulate(const Pose& rest, const HeadMotion& motion, const glm::dvec3& pivotHead);

/// Rotation matrix of angles in degrees, R = Rz * Ry * Rx.
glm::dmat3 rotationFromDegrees(const glm::dvec3& deg);
/// The angles (degrees) of a rotation R = Rz * Ry * Rx; |ry| < 90 degrees assumed.
glm::dvec3 degreesFromRotation(const glm::dmat3& r);

}  // namespace thead::core
