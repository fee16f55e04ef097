#pragma once
// The inner lip opening down the mouth's midline (internal to core/analysis; FaceAnalysis.cpp's
// mouth stage). See LipOpening.cpp and docs/analysis.md ("The lip gap").

#include <opencv2/core.hpp>

namespace thead::core::detail {

/// Tuning of measureLipOpening (fractions of the lips' own luminance or redness).
struct LipOpeningOptions {
  /// A row is part of the opening where its luminance is below this fraction of the lips beside
  /// the gap (the cavity's dark, about half the lips' in studio light: half-way is 0.75). A
  /// closed mouth's line between the lips stays above it. Default 0.75.
  double darkFraction = 0.75;
  /// Teeth: a row between the lips whose redness, 1 - G/R, is this much below the lips'.
  /// Default 0.1.
  double teethRedness = 0.1;
  /// The cavity's brown shadow above or below the teeth: a row less red than the lips by half
  /// teethRedness and darker than this fraction of them. Default 0.8.
  double shadowFraction = 0.8;
};

/// What the midline shows: the inner lip edges (rows, sub-pixel, pixel-centre coordinates)
/// and the opening between them in pixels, 0 for closed lips (then upper == lower, the row of
/// the line where the lips meet). valid is false where the midline shows no lips.
struct LipOpening {
  bool valid = false;
  double upper = 0, lower = 0;
  double openingPx = 0;
  int runBegin = 0, runEnd = 0;  ///< the rows of the opening (or the closed line's row)
};

/// The opening at column cx (three columns averaged) of a frame (8-bit BGR), searched around
/// the corner axis (row `axis`) within +-0.3 of the mouth width. The lips are the reddest rows
/// there (their redness within 0.06 of the 80th percentile); the opening is the run of rows,
/// nearest the axis, that are darker than darkFraction of the lips beside it (each edge against
/// its own lip, measured 2-4 rows beyond it) or are teeth or the cavity's shadow between the
/// lips. Its edges are where the luminance crosses that level, interpolated between rows; a
/// run of teeth ends at the row boundary. No such row: closed lips.
LipOpening measureLipOpening(const cv::Mat& bgr, int cx, double axis, double width,
                             const LipOpeningOptions& options = {});

}  // namespace thead::core::detail
