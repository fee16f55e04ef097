#pragma once
// A face track: one row per video frame with the head pose, the mouth measurements and the
// image positions of named feature points, in the manner of OpenFace's CSV. The analysis
// writes it for every sentence; the virtual talent writes the same columns as ground truth.
//
// CSV columns, in order: frame, time_s, found, confidence, rx_deg, ry_deg, rz_deg, tx_mm, ty_mm,
// tz_mm (Pose.h), mouth_width_px, mouth_height_px (inner lip gap at the midline),
// mouth_width_mm, mouth_height_mm, upper_lip_mm, lower_lip_mm (inner lip midpoints above and
// below the mouth centre in the head frame, normalized coordinates), eye_height_mm (lid gap,
// mean of both eyes), phoneme, then NAME_x, NAME_y (pixels) for every feature point.

#include <filesystem>
#include <string>
#include <vector>

#include <glm/vec2.hpp>

#include "thead/geometry/Pose.h"

namespace thead::core {

struct FaceFrame {
  int64_t frame = 0;
  double time = 0;               ///< seconds from the first frame
  bool found = false;
  double confidence = 0;         ///< 0..1
  Pose pose;
  double mouthWidthPx = 0, mouthHeightPx = 0;
  double mouthWidthMm = 0, mouthHeightMm = 0;
  double upperLipMm = 0, lowerLipMm = 0;
  double eyeHeightMm = 0;
  std::string phoneme;           ///< thesis alphabet; empty if unknown
  std::vector<glm::dvec2> points;  ///< pixels, one per FaceTrack::pointNames
};

struct FaceTrack {
  std::vector<std::string> pointNames;
  std::vector<FaceFrame> frames;
  /// Index of a named point, or -1.
  int pointIndex(const std::string& name) const;
};

/// Writes the CSV atomically. Throws IoError.
void writeFaceTrackCsv(const FaceTrack& track, const std::filesystem::path& path);
/// Reads a CSV written by writeFaceTrackCsv. Throws IoError, or DataError naming the line.
FaceTrack readFaceTrackCsv(const std::filesystem::path& path);

}  // namespace thead::core
