#pragma once
// Synthetic scans with known truth, made from a head model: the model deformed by a smooth
// random field, scanned as a cylindrical range scanner does (a Cyberware: range per angle and
// height, the outermost surface), noised along the rays, holes cut where scans have them (eyes,
// mouth) and at random, moved by a random similarity. For the fitter's tests and benchmark.

#include <cstdint>
#include <vector>

#include "thead/mesh/Scan.h"
#include "thead/mesh/ScanFit.h"
#include "thead/model/HeadModel.h"

namespace thead::mesh {

struct SyntheticScanOptions {
  uint32_t seed = 1;
  double deformationMm = 10.0;  ///< the field's largest displacement of a skin vertex
  int bumps = 8;                ///< Gaussian bumps summed into the field
  double bumpWidthMm = 45.0;
  size_t targetPoints = 100'000;  ///< points of the range map before holes (about)
  double noiseMm = 0.5;           ///< standard deviation along the ray
  double holeFraction = 0.2;      ///< of the scanned points cut away
  double angleRangeDeg = 120.0;   ///< the scan covers -range..+range about the face's direction
  bool moved = true;              ///< apply a random similarity (rotation, translation, scale 0.9-1.1)
  /// The head's up leans at most this far from the scan's +y (180: any rotation; scanners
  /// write heads about upright), any turn about it.
  double maxTiltDeg = 180.0;
  bool asMesh = true;  ///< triangulate the range map (else a point cloud)
  bool isValid() const;
};

struct SyntheticScan {
  Scan scan;                        ///< mm, the scan's frame
  std::vector<glm::vec3> clean;     ///< the same points without noise
  core::HeadModel truth;            ///< the deformed head, head frame, at the scanned size
  Similarity placement;             ///< truth head frame -> scan frame (rotation and translation; scale 1)
  std::vector<LandmarkPair> pairs;  ///< every scan landmark's true place on the scan
};

/// Makes a synthetic scan of model (see the file comment).
SyntheticScan makeSyntheticScan(const core::HeadModel& model, const SyntheticScanOptions& options = {});

}  // namespace thead::mesh
