#pragma once
// A face track: one row per video frame with the head pose, the mouth measurements and the
// image positions of named feature points, in the manner of OpenFace's CSV. The analysis
// writes it for every sentence; the virtual talent writes the same columns as ground truth.
//
// CSV columns, in order: frame, time_s, found, confidence, flags (FaceFlags), rx_deg, ry_deg, rz_deg, tx_mm, ty_mm,
// tz_mm (Pose.h), mouth_width_px, mouth_height_px (inner lip gap at the midline),
// mouth_width_mm, mouth_height_mm, upper_lip_mm, lower_lip_mm (inner lip midpoints above and
// below the mouth centre in the head frame, normalized coordinates), eye_height_mm (lid gap,
// mean of both eyes), phoneme, then NAME_x, NAME_y (pixels) for every feature point; "nan" for a
// value not measured (a feature lost).

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "thead/geometry/Pose.h"

namespace thead::core {

/// Why a frame is not (fully) found: bits of FaceFrame::flags.
namespace face_flags {
inline constexpr uint32_t kNoFace = 1;           ///< no face region
inline constexpr uint32_t kFeatureLost = 2;      ///< a pose feature (eye corner, nostril) not found
inline constexpr uint32_t kNotThisFace = 4;      ///< the points do not fit the person's layout
inline constexpr uint32_t kPoseImplausible = 8;  ///< reprojection too large or head turned past 30 degrees
inline constexpr uint32_t kHeld = 16;            ///< a feature held from the last frame (a blink)
inline constexpr uint32_t kMouthLost = 32;       ///< no lip region
inline constexpr uint32_t kShapeEyes = 64;  ///< the eyes from the shape/texture filter (colour and kernels found none)
inline constexpr uint32_t kCascadeFace =
    128;  ///< the face's box from OpenCV's face cascade (no region of the person's colours)
inline constexpr uint32_t kMotionFace =
    256;  ///< the face's box from the motion since the last frame (no colours, no cascade)
/// The lips found lay away from where the person's layout puts the mouth (with kMouthLost; their
/// points cleared).
inline constexpr uint32_t kMouthOffLayout = 512;
}  // namespace face_flags

struct FaceFrame {
  int64_t frame = 0;
  double time = 0;  ///< seconds from the first frame
  bool found = false;
  double confidence = 0;  ///< 0..1
  uint32_t flags = 0;     ///< face_flags bits
  Pose pose;
  double mouthWidthPx = 0, mouthHeightPx = 0;
  double mouthWidthMm = 0, mouthHeightMm = 0;
  double upperLipMm = 0, lowerLipMm = 0;
  double eyeHeightMm = 0;
  std::string phoneme;  ///< thesis alphabet; empty if unknown
  /// The skin's colour (median B, G, R of the cheeks, FaceModel::skinReferenceBgr) in the
  /// frame as analysed; NaN where the pose points were not all found. Not in the CSV.
  glm::dvec3 skinBgr{std::nan(""), std::nan(""), std::nan("")};
  /// The gains (B, G, R) this frame was multiplied by before analysis (analyzeVideo's white
  /// balance); 1 unless its sentence was lit otherwise. Not in the CSV.
  glm::dvec3 colourGains{1.0, 1.0, 1.0};
  std::vector<glm::dvec2> points;  ///< pixels, one per FaceTrack::pointNames
};

struct FaceTrack {
  std::vector<std::string> pointNames;
  std::vector<FaceFrame> frames;
  /// The sentence's per-channel gains (B, G, R) the frames were multiplied by before analysis
  /// -- 1 unless it was lit otherwise than the training frames (see analyzeVideo); each frame's
  /// own, which follow the light through the sentence, are FaceFrame::colourGains. Not in the CSV.
  glm::dvec3 colourGains{1.0, 1.0, 1.0};
  /// Index of a named point, or -1.
  int pointIndex(const std::string& name) const;
};

/// Writes the CSV atomically. Throws IoError.
void writeFaceTrackCsv(const FaceTrack& track, const std::filesystem::path& path);
/// Reads a CSV written by writeFaceTrackCsv. Throws IoError, or DataError naming the line.
FaceTrack readFaceTrackCsv(const std::filesystem::path& path);

}  // namespace thead::core
