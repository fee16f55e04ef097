#pragma once
// The fitter's stages behind fitHeadToScan (internal to mesh/).

#include <vector>

#include "FitGeometry.h"
#include "NearestPoints.h"
#include "thead/mesh/ScanFit.h"

namespace thead::mesh::detail {

/// The scan in the head frame, with what the ICP asks of it.
struct ScanInHead {
  std::vector<glm::vec3> points;   ///< mm, head frame
  std::vector<glm::vec3> normals;  ///< unit, outward
  std::vector<bool> border;        ///< on the border of a hole (meshes only)
  double spacing = 1.0;            ///< median distance to the nearest other point, mm
  const NearestPoints* index = nullptr;
};

/// Stage 2: moves every vertex of the skin parts (and the globes and teeth rigidly) by the
/// displacements at the pairs, interpolated on the head's cylinder. at[i] is pair i's place on
/// the model (head frame), to[i] where it must go.
/// A facial part (one with a ring grid) whose quads the field bends past maxNonPlanarity takes
/// the field's best affine map (which keeps its quads as flat as they were) plus as much of the
/// rest of the field as keeps them within maxNonPlanarity.
void warpCylindrically(core::HeadModel& model, const std::vector<glm::dvec3>& at, const std::vector<glm::dvec3>& to,
                       double widthMm, double maxNonPlanarity);

/// A landmark term of the ICP: vertex of the part should come to target.
struct VertexTarget {
  int vertex = 0;
  glm::dvec3 target{0.0};
};

/// Stage 3 for one part: optimal-step non-rigid ICP to the scan. The stiffness schedule
/// descends while the part's quads stay within maxNonPlanarity (HeadPart::maxQuadNonPlanarity;
/// 0: no limit); the last stiffness that kept them is the result. Returns the vertices matched
/// in the last iteration; stops early (returning what it has) when progress asks to cancel.
size_t refinePart(core::HeadPart& part, const ScanInHead& scan, const std::vector<VertexTarget>& landmarks,
                  const ScanFitOptions& options, double maxNonPlanarity, core::ProgressSink* progress,
                  double progressFrom, double progressTo);

/// Per vertex: the point-to-plane distance to the nearest scan point, -1 beyond maxDistanceMm.
std::vector<float> residualsToScan(const core::HeadPart& part, const ScanInHead& scan, double maxDistanceMm);

}  // namespace thead::mesh::detail
