#pragma once
// The inner lip opening down the mouth's midline (internal to core/analysis; FaceAnalysis.cpp's
// mouth stage). See LipOpening.cpp and docs/analysis.md ("The lip gap").

#include <vector>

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
  /// A row as red as the lips but darker than this fraction of the brightest lips (their 80th
  /// percentile) is the cavity, not lip. Default 0.6.
  double cavityFraction = 0.6;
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

/// What tells a highlight on a lip (lipOuterEdge): per row of the midline its luminance and
/// whether it is of the person's lip colour, and the lips' mean luminance; empty: no highlights.
struct LipHighlight {
  std::vector<double> lum;
  std::vector<char> lipColour;
  double lipLum = 0;
  double marginLum = 3;  ///< lighter by at least this many grey levels. Default 3.
};

/// The outer edge of a lip, sub-pixel, as an eye places the lip's border on a blurred frame:
/// where the midline's redness (1 - G/R per row) crosses half-way between the lip's reddest row
/// and the skin beyond it (the least red tenth of the rows from 3 past the reddest to 5 past the
/// lip colour's reach or 10 past the reddest), looked for from the skin inwards; a highlight
/// (a row of the person's lip colour lighter than the lips and than that skin: the light on a
/// lip's upper face) is lip however little red it is, the border then at its outer edge. from: the
/// first lip row beyond the opening; last: the last row of lip colour found going away from it
/// (step +1 down, -1 up); a reach that stopped inside the lip, or ran on into the shadow under
/// it or skin of a similar hue, still gives the lip's border. Returns the edge as a fractional
/// row index into red, NaN where there is no crossing.
double lipOuterEdge(const std::vector<double>& red, int from, int last, int step, const LipHighlight& highlight = {});

/// A mouth corner at the end of the dark line where the lips meet, as an eye places it: from
/// `corner` (the lip colour's extreme; 8-bit BGR frame) the line is followed outwards (away
/// from the column centreX), its row the darkest within a row of the last, and ends where its
/// depth (the luminance 5 rows above and below less the line's) falls under half its depth 3-8
/// columns inside the start. A lip colour that stops short of a corner (a closed smile's
/// upturned end, pale lips) is so carried to the line's end, at most maxShare of the mouth width
/// beyond it; a colour reaching a pixel or two past the line's end is brought back. Returns corner
/// unchanged where the line is too faint (under minDepth grey levels) to follow.
cv::Point2d lipLineEnd(const cv::Mat& bgr, cv::Point2d corner, double centreX, double width, double maxShare = 0.25,
                       double minDepth = 8);

}  // namespace thead::core::detail
