#pragma once
// A model's alpha masks (thesis §2.3.3, Eq. 2-1, 2-2) as a technician edits them: the contours
// checked before they are used, the alpha they give in a part's view, which samples a mask cuts
// (their lips outside its opaque region, from the stored feature points), and contours fitted to
// the samples (beyond the thesis). ModelDatabase::setMask saves one as an undoable edit.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "thead/database/ModelDatabase.h"
#include "thead/model/MaskContours.h"
#include "thead/samples/PartNormalizer.h"

namespace thead::core {

/// The first reason a pair of contours cannot make a mask: a contour of fewer than 3 points, a
/// point that is not finite, a contour that crosses itself, an inner contour that crosses or
/// leaves the outer one. nullopt when they are fine.
std::optional<std::string> contourProblem(const PartContours& contours);

/// A normalized part of the model (one a mask applies to), or DataError naming those it has.
const ModelPart& maskablePart(const ModelDatabase& db, const std::string& part);

/// Which contour of a pair an edit is of.
enum class MaskContour { Inner, Outer };

/// The mask editor's edits of a pair of contours (generic head frame, mm), each returning the new
/// pair unchecked (contourProblem says whether it may be used). mirrorAxisX: the same edit made
/// mirrored across x = mirrorAxisX on the point's partner (the point of the same contour nearest
/// the mirrored position; none when that is the point itself, on the axis).
PartContours movedPoint(const PartContours& c, MaskContour which, size_t index, glm::dvec2 to,
                        std::optional<double> mirrorAxisX = std::nullopt);
/// A point inserted after `index` (on the edge to the next point).
PartContours insertedPoint(const PartContours& c, MaskContour which, size_t afterIndex, glm::dvec2 at);
PartContours removedPoint(const PartContours& c, MaskContour which, size_t index);
/// The whole contour moved by `by` mm, or scaled by `factor` about its centroid.
PartContours movedContour(const PartContours& c, MaskContour which, glm::dvec2 by);
PartContours scaledContour(const PartContours& c, MaskContour which, double factor);

/// The part's alpha (CV_32F, 0..1, the view's size): Eq. 2-2 over the contours moved by the
/// view's offsetMm (the contours are kept in the generic model's head frame, as the build did).
cv::Mat partAlpha(const PartContours& contours, const PartView& view);

/// The head-frame points (mm) of a frame's lips, from its stored features: the outer upper and
/// lower lip midpoints at x = centreX (the mouth view's offsetMm.x: the talent's mouth centre)
/// and the two corners (the corner distance apart, level with the midpoints' mean). Empty when
/// the frame's mouth was not measured.
std::vector<glm::dvec2> lipPoints(const ModelFrame& frame, double centreX = 0);

/// The feature points a part's mask must hold in a frame, from the frame's stored features: the
/// mouth's lips (lipPoints); an eye's lids: its two corners (the head model's landmarks; a blink
/// does not move them) and the lid midpoints half the stored lid gap above and below the globe's
/// centre.
class PartFeatures {
 public:
  /// Throws DataError for a part with no stored features (not the mouth or an eye), or an eye
  /// without the head model's eye landmarks (head: the model's head, needed for the eyes).
  explicit PartFeatures(const PartView& view, const HeadModel* head = nullptr);
  const PartView& view() const { return view_; }
  /// "lips" or "lids".
  const std::string& name() const { return name_; }
  /// Head-frame mm, the view's offset included; empty when the frame's feature was not measured.
  std::vector<glm::dvec2> points(const ModelFrame& frame) const;

 private:
  PartView view_;
  std::string name_;
  glm::dvec2 cornerA_{0.0}, cornerB_{0.0}, centre_{0.0};  // an eye's, head-frame mm
};

struct MaskCoverage {
  std::string feature = "lips";    ///< what was checked: "lips" or "lids"
  int64_t checked = 0;             ///< kept frames with the feature measured
  std::vector<int64_t> cutFrames;  ///< frame ids whose feature points leave the opaque region
  int64_t outsideView = 0;         ///< of those, frames whose points leave the part's view itself (no mask holds them)
  /// "mouth: the mask cuts the lips of 37 of 400 samples (5 of them reach outside the view)".
  std::string summary(const std::string& part) const;
};

/// Which kept frames' feature points leave the part's opaque region (alpha below `opaque`,
/// default 0.99) of alpha (CV_32F of the view's size).
MaskCoverage maskCoverage(const std::vector<ModelFrame>& frames, const cv::Mat& alpha, const PartFeatures& features,
                          double opaque = 0.99);

struct MaskFitOptions {
  double marginMm = 1.5;  ///< the inner contour this far outside the outermost feature points
  double rampMm = 6.0;    ///< the outer contour this far outside the inner one (the fade)
  /// > 0: a feature point farther than this many robust SDs (1.4826 MAD) from the median of its
  /// kind (upper, lower, corner) is taken as mis-measured and left out of the fit. 0 (default):
  /// every point inside the view is held.
  double outlierSds = 0;
  /// The largest distance (mm) the fitted contours' points may cut off the regions' outlines:
  /// these are thinned to the few points a technician edits (Douglas-Peucker), drawn as smooth
  /// curves. 0: the outlines' polygons.
  double simplifyMm = 0.3;
  bool isValid(std::string* why = nullptr) const;
};

/// Contours proposed from the samples (beyond the thesis): the inner region the convex hull of the
/// kept frames' feature points (mis-measured ones left out, MaskFitOptions::outlierSds) grown by
/// marginMm, the outer one that grown by rampMm, outlined, thinned to a few points and smooth;
/// the fade ends inside the view, so the inner contour keeps a ramp from the view's border
/// (points beyond it stay cut: the view is too small for them). around (the current mask, say):
/// the regions are joined to its own, so that its shape stays where the features stay inside it
/// (the chin of an open mouth, an eye's brow) and its fade is kept where the inner region did not
/// grow (rampMm where it did). In the generic head frame, as ModelDatabase::setMask takes them.
/// Throws DataError when no frame has the feature measured.
PartContours fitMaskToSamples(const std::vector<ModelFrame>& frames, const PartFeatures& features,
                              const MaskFitOptions& options = {}, const PartContours* around = nullptr);

}  // namespace thead::core
