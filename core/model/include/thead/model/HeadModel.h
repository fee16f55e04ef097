#pragma once
// The hierarchical head model of thesis §2.3 (Fig. 2.1, 2.2): a base face and facial parts
// (mouth with lips, cheeks and chin; two eye parts with the brows; two eye globes; teeth), each
// an "average" 3D shape of polygons (mostly quads) in millimetres in one head frame (axes in
// thead/geometry/Pose.h), with texture coordinates, and named landmarks.
//
// Parts built as grids (the mouth and eye parts: rings around the opening, segments around
// it) record their layout, so that deformers (the virtual talent's lips and lids) can address
// "ring r, segment s" as vertex r * segments + s. Ring 0 is the opening (inner lip contour,
// lid contour); segment 0 is on the +x side (the talent's left mouth corner), counting
// counter-clockwise as seen by the viewer (upward first).

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace thead::core {

/// Part names of the generic model.
namespace parts {
inline constexpr const char* kBase = "base";
inline constexpr const char* kMouth = "mouth";
inline constexpr const char* kEyeLeft = "eye-left";  ///< the talent's left eye (viewer's right, +x)
inline constexpr const char* kEyeRight = "eye-right";
inline constexpr const char* kGlobeLeft = "globe-left";
inline constexpr const char* kGlobeRight = "globe-right";
inline constexpr const char* kTeeth = "teeth";
}  // namespace parts

/// Landmark names of the generic model (thesis §2.6.1, §3.4.3).
namespace landmarks {
inline constexpr const char* kEyeLeftOuter = "eye-left-outer";
inline constexpr const char* kEyeLeftInner = "eye-left-inner";
inline constexpr const char* kEyeRightInner = "eye-right-inner";
inline constexpr const char* kEyeRightOuter = "eye-right-outer";
inline constexpr const char* kNostrilLeft = "nostril-left";
inline constexpr const char* kNostrilRight = "nostril-right";
inline constexpr const char* kMouthLeft = "mouth-left";
inline constexpr const char* kMouthRight = "mouth-right";
inline constexpr const char* kUpperLip = "upper-lip";  ///< inner contour, midline
inline constexpr const char* kLowerLip = "lower-lip";  ///< inner contour, midline
inline constexpr const char* kUpperLipOuter = "upper-lip-outer";
inline constexpr const char* kLowerLipOuter = "lower-lip-outer";
inline constexpr const char* kBrowLeftInner = "brow-left-inner";
inline constexpr const char* kBrowLeftOuter = "brow-left-outer";
inline constexpr const char* kBrowRightInner = "brow-right-inner";
inline constexpr const char* kBrowRightOuter = "brow-right-outer";
inline constexpr const char* kSkullBase = "skull-base";  ///< centre of head rotation (Fig. 3.19)
inline constexpr const char* kNeckBase = "neck-base";    ///< where the neck meets the shoulders
inline constexpr const char* kEyeLeftCentre = "globe-left-centre";
inline constexpr const char* kEyeRightCentre = "globe-right-centre";
}  // namespace landmarks

/// Grid layout of a ring-shaped part (see the file comment).
struct RingGrid {
  int rings = 0;     ///< rings of vertices (ring 0 = the opening)
  int segments = 0;  ///< vertices per ring
  int vertex(int ring, int segment) const { return ring * segments + ((segment % segments) + segments) % segments; }
};

struct HeadPart {
  std::string name;
  std::string parent;                   ///< the part it hangs from ("" for the base face)
  std::string role;                     ///< one line: what it is
  std::vector<glm::dvec3> vertices;     ///< mm, head frame
  std::vector<glm::dvec2> texcoords;    ///< one per vertex, [0,1]^2, v up
  std::vector<std::vector<int>> faces;  ///< polygons, counter-clockwise seen from outside
  std::optional<RingGrid> grid;         ///< for ring-shaped parts
  bool closedOpening = false;           ///< ring 0 encloses a hole (lips, lids)

  size_t quadCount() const;
  /// How planar the quads are: the largest distance of a quad's fourth vertex from the plane
  /// of its first three, relative to the quad's mean diagonal (0 = flat).
  double maxQuadNonPlanarity() const;
};

/// A landmark: a fixed point of the head frame, or one that follows a vertex of a part (so a
/// deformed part moves it).
struct Landmark {
  std::string name;
  std::string part;          ///< the part it belongs to
  glm::dvec3 position{0.0};  ///< mm, head frame, in the undeformed model
  int vertex = -1;           ///< index of the vertex it follows in part, or -1
  std::string description;
};

struct HeadModel {
  static constexpr int kVersion = 1;
  std::string name = "generic";
  std::string units = "mm";
  std::vector<HeadPart> parts;
  std::vector<Landmark> landmarks;

  const HeadPart* part(const std::string& name) const;
  HeadPart* part(const std::string& name);
  const Landmark* landmark(const std::string& name) const;
  /// A landmark's position (following its vertex, if any). Throws DataError if it is unknown.
  glm::dvec3 landmarkPosition(const std::string& name) const;
  /// The positions of several landmarks, in order (e.g. the pose features of the analysis).
  std::vector<glm::dvec3> landmarkPositions(const std::vector<std::string>& names) const;

  /// The first problem found: parts missing or with broken indices, a parent unknown, a landmark
  /// missing or pointing past its part, quads of a facial part (mouth, eyes: the parts whose
  /// samples are texture-mapped, §2.3.2) bent out of plane by more than maxNonPlanar of their
  /// diagonal. nullopt if none.
  std::optional<std::string> problem(double maxNonPlanar = 0.3) const;

  /// Scales the model about the origin by per-axis factors (a talent's head size).
  void scale(const glm::dvec3& factors);
  /// The model scaled so that the outer eye corners are eyeSpanMm apart and the eye line to
  /// mouth-corner line distance is eyeMouthMm (the two sizes a technician measures).
  HeadModel scaledTo(double eyeSpanMm, double eyeMouthMm) const;

  /// The hierarchy and sizes as JSON text (parts with parent, role, vertex/quad counts, grid,
  /// bounds; landmarks with positions): the description file of a model folder.
  std::string describeJson() const;
};

/// Landmarks the generic model must have, in a fixed order (the order of the CSV columns).
const std::vector<std::string>& requiredLandmarks();
/// Parts the generic model must have.
const std::vector<std::string>& requiredParts();

}  // namespace thead::core
