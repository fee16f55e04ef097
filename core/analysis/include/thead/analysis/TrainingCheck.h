#pragma once
// The technician's training checked where it is made (issue 25): each marked frame analysed
// with the model trained from it -- every point should land on its mark -- and the colour
// rectangles checked against the other classes -- a lip rectangle that grazes the skin, a skin
// patch in the hair -- each finding with what to fix. `thead analyze --train` prints it.

#include <string>
#include <vector>

#include "thead/analysis/FaceAnalysis.h"
#include "thead/geometry/Camera.h"

namespace thead::core {

struct TrainingCheckOptions {
  double pointTolerancePx = 1.5;  ///< a point this far or further from its mark is reported; default 1.5 px
  /// A colour rectangle whose pixels fall into another class's boxes this often (or into its
  /// own this seldom) is reported; default 0.2.
  double foreignShare = 0.2;
  bool isValid(std::string* why = nullptr) const;
};

struct MarkedFrameCheck {
  std::string sentence;
  int64_t frame = 0;
  bool found = false;
  uint32_t flags = 0;                               ///< the analysis's face_flags on the frame
  std::string worstPoint;                           ///< the point furthest from its mark
  double worstErrorPx = 0;                          ///< its distance from the mark
  double openingErrorPx = 0;                        ///< measured - marked inner lip opening (NaN: not both marked)
  int pointsOff = 0;                                ///< points at or beyond the tolerance
  std::vector<std::pair<std::string, double>> off;  ///< those points and their distances, px
  /// One line: "bbaf2n 24: found, worst point mouth-left 0.8 px from its mark, lip opening +0.3
  /// px against the marks" (the CLI's and the examiner's training dock's).
  std::string summary() const;
};

struct ColourRegionCheck {
  AnalysisTraining::ColourRegion region;
  double ownShare = 0;      ///< of its pixels in its own class's boxes
  double foreignShare = 0;  ///< in another class's (skin for lips and hair, lips or hair for skin)
  std::string other;        ///< that class
};

struct TrainingCheckReport {
  std::vector<MarkedFrameCheck> frames;    ///< every marked frame with its image
  std::vector<ColourRegionCheck> regions;  ///< only the regions that do not separate
  /// One line per finding, saying what to fix; empty when the training is sound.
  std::vector<std::string> findings;
  bool ok() const { return findings.empty(); }
};

/// Analyses each marked frame of the training (images loaded by sampleRegions) with the model
/// and compares the points with the marks; checks each colour region's pixels against the
/// model's classes. Throws DataError for invalid options.
TrainingCheckReport checkTraining(const AnalysisTraining& training, const FaceModel& model,
                                  const CameraIntrinsics& camera, const TrainingCheckOptions& options = {});

}  // namespace thead::core
