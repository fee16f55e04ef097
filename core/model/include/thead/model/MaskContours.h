#pragma once
// The two contours of a facial part's alpha mask (thesis §2.3.3, Eq. 2-2): inside the inner
// contour the part's samples are opaque, outside the outer contour transparent, in between they
// fade. Contours are closed curves through their points in the head frame (x, y in millimetres,
// frontal view), so one pair serves every normalized sample of the part whatever its resolution:
// polygons (the generic model's, from its rings) or smooth curves (the mask editor's). The generic model
// ships default contours (masks.json beside its parts); the mask editor app edits them.

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec2.hpp>

#include "thead/model/HeadModel.h"

namespace thead::core {

struct PartContours {
  std::vector<glm::dvec2> inner;  ///< IC: the points of a closed contour, head-frame mm
  std::vector<glm::dvec2> outer;  ///< OC: encloses the inner contour
  /// true: each contour is the smooth closed curve through its points (centripetal Catmull-Rom);
  /// false (default, the generic model's): the polygon of its points.
  bool smooth = false;

  /// The closed curve a contour stands for, as a polygon: its points when not smooth, else the
  /// smooth curve sampled kCurveSteps times between each two points (mm).
  std::vector<glm::dvec2> innerCurve() const;
  std::vector<glm::dvec2> outerCurve() const;
  static constexpr int kCurveSteps = 8;
  bool operator==(const PartContours&) const = default;
};

/// The closed centripetal Catmull-Rom curve through the points (it passes through each, does not
/// overshoot into loops or cusps), sampled `steps` times per span, starting at points[0]. Fewer
/// than 3 points: the points themselves.
std::vector<glm::dvec2> closedSmoothCurve(const std::vector<glm::dvec2>& points, int steps);

struct MaskContours {
  static constexpr int kVersion = 2;  ///< 2: a part's "curve" (written only when one is smooth)
  static constexpr const char* kFileName = "masks.json";
  std::map<std::string, PartContours> parts;  ///< by part name (mouth, eye-left, eye-right)

  const PartContours* find(const std::string& part) const;
  /// The first problem: a contour with fewer than 3 points, an inner point outside its outer
  /// contour. nullopt if none.
  std::optional<std::string> problem() const;
};

/// The default contours of the ring-shaped facial parts, from their rings: for the mouth, the
/// inner contour a quarter of the way from the cheek ring to the border (lips, cheeks and the
/// chin of an open mouth, Fig. 2.4) and the outer one at 80%; for the eyes, the ring around the
/// brows and again 80% of the way to the border.
MaskContours defaultMaskContours(const HeadModel& model);

/// Writes the contours as JSON (thead-mask-contours v1), atomically. Throws IoError.
void writeMaskContours(const MaskContours& contours, const std::filesystem::path& path);
/// Reads a file written by writeMaskContours. Throws IoError, or DataError naming the file for
/// malformed content, a newer version or invalid contours.
MaskContours readMaskContours(const std::filesystem::path& path);

}  // namespace thead::core
