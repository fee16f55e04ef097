#pragma once
// Landmark files for scan fitting (name, x, y, z: which model landmark is where on the scan), in
// JSON (thead-scan-landmarks, with its units) or CSV (name,x,y,z; a header line and a
// "# units: mm" line optional), so that
// pairs can be picked in the app, proposed by `thead scan landmarks`, or come from another tool;
// and the automatic proposals.

#include <filesystem>
#include <string>
#include <vector>

#include "thead/base/Progress.h"
#include "thead/mesh/Scan.h"
#include "thead/mesh/ScanFit.h"

namespace thead::mesh {

/// Reads a landmark file (.json or .csv), positions converted to mm: the file's own units (JSON
/// "units", CSV "# units: X") when it says them, else fileUnit (the scan's unit: points picked in another tool are in
/// the scan file's units). Throws core::IoError, core::DataError naming the file and line / entry.
std::vector<LandmarkPair> readLandmarkPairs(const std::filesystem::path& path, LengthUnit fileUnit);

/// Writes a landmark file (.json or .csv by extension), positions in mm (the file says so).
void writeLandmarkPairs(const std::vector<LandmarkPair>& pairs, const std::filesystem::path& path);

struct LandmarkProposalOptions {
  /// Refines the proposals by a non-rigid fit of the model's face to the scan (off: the places
  /// the rigid alignment gives).
  bool refine = true;
  /// The scan file's up direction when known (a unit axis, e.g. (0, 1, 0)); zero: told by the
  /// nasal bridge, or the file's +y (most scanners' up) where the profile cannot tell.
  glm::dvec3 up{0.0};
  bool isValid() const { return true; }
};

struct LandmarkProposals {
  std::vector<LandmarkPair> pairs;  ///< every scanLandmarkNames() entry, on the scan (mm)
  Similarity alignment;             ///< the generic head (head frame) -> scan found
  double alignmentResidualMm = 0;   ///< mean distance of the aligned face to the scan
  double matchedFraction = 0;       ///< of the model's face vertices that found the scan
  std::string how;                  ///< one line: how they were found, for the user
};

/// Proposes where the model's landmarks are on a scan (mm) of any pose: the face's frame found
/// from the nose tip, the face's plane and its symmetry plane; the model's face aligned to the
/// scan from it by ICP turning only about the symmetry plane's normal, with scale; then (refine)
/// the face fitted non-rigidly and its landmarks read off. Throws core::DataError when no nose
/// or face is found.
LandmarkProposals proposeLandmarks(const Scan& scan, const core::HeadModel& model,
                                   const LandmarkProposalOptions& options = {}, core::ProgressSink* progress = nullptr);

}  // namespace thead::mesh
