#pragma once
// Fitting the hierarchical head model to a talent's 3D scan (thesis §2.4.7, §4.1.1), in stages:
//  1. a similarity (Umeyama: rotation, translation, one scale) from landmark pairs, the model's
//     landmarks against the same points picked on the scan;
//  2. the thesis's step: every vertex moved by the pairs' displacements, interpolated over the
//     cylinder about the head's vertical axis (Gaussian radial basis functions of arc length and
//     height, displacements in radial, tangential and vertical components);
//  3. beyond the thesis: optimal-step non-rigid ICP (Amberg, Romdhani, Vetter 2007) part by part,
//     a stiffness schedule, the landmarks as terms, scan points too far, facing away, or on the
//     border of a hole not used;
//  4. the report: the distance from the scan to the fitted surface over the face, each
//     landmark's error, time per stage.
// The fitted head stays in the head frame (thesis axes, mm) at the talent's size: the scan is
// brought into it by the inverse of the similarity's rotation and translation, the model scaled.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "thead/base/Progress.h"
#include "thead/mesh/Scan.h"
#include "thead/model/HeadModel.h"

namespace thead::mesh {

/// A model landmark (by name) and where it is on the scan (mm, the scan's frame).
struct LandmarkPair {
  std::string name;
  glm::dvec3 scan{0.0};
};

/// x -> scale * rotation * x + translation.
struct Similarity {
  double scale = 1.0;
  glm::dmat3 rotation{1.0};
  glm::dvec3 translation{0.0};
  glm::dvec3 apply(const glm::dvec3& x) const { return scale * (rotation * x) + translation; }
};

/// Umeyama's least-squares similarity taking from[i] to to[i] (withScale false: a rigid motion,
/// scale 1); at least 4 pairs, not all on a line. Throws core::DataError otherwise.
Similarity similarityFromPairs(const std::vector<glm::dvec3>& from, const std::vector<glm::dvec3>& to,
                               bool withScale = true);

struct ScanFitOptions {
  /// Runs the non-rigid ICP after the interpolation (stage 3); off: the thesis's fit.
  bool refine = true;
  /// Width of the interpolation's radial basis functions, mm of arc length and height.
  double interpolationWidthMm = 35.0;
  /// The ICP's stiffness schedule, first to last (Amberg's alpha, per edge).
  std::vector<double> stiffness{100.0, 50.0, 20.0, 10.0, 5.0, 2.0, 1.0, 0.5, 0.2};
  /// ICP iterations at each stiffness.
  int iterationsPerStiffness = 3;
  /// Weight of the landmark terms against one surface correspondence.
  double landmarkWeight = 10.0;
  /// Scan points farther than this from the surface (mm) are not matched.
  double maxDistanceMm = 12.0;
  /// Nor those whose normal is more than this many degrees from the surface's.
  double maxNormalAngleDeg = 60.0;
  /// Neighbours used to estimate a point cloud's normals.
  int normalNeighbours = 12;
  /// Margin around the landmarks' box that counts as the face in the report, mm.
  double faceMarginMm = 15.0;
  bool isValid() const;
};

struct LandmarkError {
  std::string name;
  double afterSimilarityMm = 0;  ///< the pair's distance after stage 1
  double fittedMm = 0;           ///< after the whole fit
};

/// Distances from scan points to a surface, mm.
struct SurfaceDistance {
  size_t points = 0;
  double mean = 0, median = 0, p95 = 0, max = 0;
};

struct ScanFitReport {
  core::HeadModel head;   ///< the fitted head, head frame, mm
  Similarity similarity;  ///< model (head frame, generic size) -> scan
  std::vector<LandmarkError> landmarks;
  SurfaceDistance distance;  ///< scan -> fitted surface over the face region
  /// The face region (head frame, mm): scan points inside this box and in front of the head's
  /// axis (z above faceFrontZ) are the face the distance is measured over.
  glm::dvec3 faceLow{0.0}, faceHigh{0.0};
  double faceFrontZ = 0;
  /// Per skin part (base, mouth, eyes), per vertex: the distance to the scan surface, mm; -1
  /// where no scan point is within maxDistanceMm (a hole, the back of the head).
  std::map<std::string, std::vector<float>> vertexResidualMm;
  struct Stage {
    std::string name;
    double seconds = 0;
  };
  std::vector<Stage> stages;
  size_t scanPoints = 0;
  size_t matchedVertices = 0;  ///< vertices with a scan correspondence in the last ICP iteration
  bool cancelled = false;
  std::vector<std::string> warnings;
};

/// Fits model to scan (mm) from pairs (names of model landmarks; every name must be one of the
/// model's). Throws core::DataError for fewer than 4 usable pairs or an unknown name. The result
/// passes HeadModel::problem.
ScanFitReport fitHeadToScan(const core::HeadModel& model, const Scan& scan, const std::vector<LandmarkPair>& pairs,
                            const ScanFitOptions& options = {}, core::ProgressSink* progress = nullptr);

/// Distances from points to the surface of the model's skin parts (base, mouth, eyes), mm;
/// the median and percentiles over the points given.
SurfaceDistance distanceToSurface(const std::vector<glm::vec3>& points, const core::HeadModel& model);

/// The points a scan fit pairs: the model's landmarks on the skin a scanner sees (eye and mouth
/// corners, nostrils, lips, brows) and the fitter's own "nose-tip" (the base's most forward
/// vertex on the midline between eyes and nostrils), in the order the app lists them.
const std::vector<std::string>& scanLandmarkNames();

/// Name of the fitter's nose-tip point.
inline constexpr const char* kNoseTip = "nose-tip";

/// Where a fit point is on the model (head frame, mm): a landmark, or the nose tip. Throws
/// core::DataError for a name that is neither.
glm::dvec3 fitPointPosition(const core::HeadModel& model, const std::string& name);

}  // namespace thead::mesh
