#include "thead/database/ModelMasks.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>

#include <opencv2/imgproc.hpp>

#include "thead/base/Error.h"
#include "thead/samples/AlphaMask.h"

namespace thead::core {

namespace {

constexpr int kCirclePoints = 12;      // points of the circle each hull vertex is grown by
constexpr double kMinRampShare = 0.5;  // near the view's border the fade may shrink to this share of its width

double cross(glm::dvec2 o, glm::dvec2 a, glm::dvec2 b) { return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x); }

/// Whether segments ab and cd cross (touching at an end does not count).
bool segmentsCross(glm::dvec2 a, glm::dvec2 b, glm::dvec2 c, glm::dvec2 d) {
  const double d1 = cross(c, d, a), d2 = cross(c, d, b), d3 = cross(a, b, c), d4 = cross(a, b, d);
  return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

bool crossesItself(const std::vector<glm::dvec2>& p) {
  const size_t n = p.size();
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;  // neighbours through the closing edge
      if (segmentsCross(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n])) return true;
    }
  return false;
}

bool crossEachOther(const std::vector<glm::dvec2>& a, const std::vector<glm::dvec2>& b) {
  for (size_t i = 0; i < a.size(); ++i)
    for (size_t j = 0; j < b.size(); ++j)
      if (segmentsCross(a[i], a[(i + 1) % a.size()], b[j], b[(j + 1) % b.size()])) return true;
  return false;
}

bool inside(const std::vector<glm::dvec2>& poly, glm::dvec2 q) {
  bool in = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++)
    if ((poly[i].y > q.y) != (poly[j].y > q.y) &&
        q.x < (poly[j].x - poly[i].x) * (q.y - poly[i].y) / (poly[j].y - poly[i].y) + poly[i].x)
      in = !in;
  return in;
}

/// The convex hull of the points each grown by a circle of radius r, counter-clockwise.
std::vector<glm::dvec2> grownHull(const std::vector<glm::dvec2>& points, double r) {
  std::vector<cv::Point2d> in;
  for (const auto& p : points)
    for (int k = 0; k < (r > 0 ? kCirclePoints : 1); ++k) {
      const double a = 2 * std::numbers::pi * k / kCirclePoints;
      in.emplace_back(p.x + r * std::cos(a), p.y + r * std::sin(a));
    }
  std::vector<cv::Point2f> f(in.begin(), in.end()), hull;
  cv::convexHull(f, hull);
  std::vector<glm::dvec2> out;
  for (const auto& h : hull) out.push_back({h.x, h.y});
  return out;
}

std::vector<glm::dvec2> shifted(std::vector<glm::dvec2> poly, glm::dvec2 by) {
  for (auto& p : poly) p += by;
  return poly;
}

/// A fine raster over a box of the head frame (mm) on which the fit joins and grows regions.
class RegionGrid {
 public:
  static constexpr double kPxPerMm = 8;  // 0.125-mm cells
  RegionGrid(glm::dvec2 lo, glm::dvec2 hi) : lo_(lo - kBorderMm), hi_(hi + kBorderMm) {
    size_ = cv::Size(static_cast<int>(std::ceil((hi_.x - lo_.x) * kPxPerMm)),
                     static_cast<int>(std::ceil((hi_.y - lo_.y) * kPxPerMm)));
  }
  cv::Point2f toCell(glm::dvec2 mm) const {
    return {static_cast<float>((mm.x - lo_.x) * kPxPerMm), static_cast<float>((hi_.y - mm.y) * kPxPerMm)};
  }
  glm::dvec2 toMm(cv::Point2f cell) const { return {lo_.x + cell.x / kPxPerMm, hi_.y - cell.y / kPxPerMm}; }
  /// 255 inside the polygon.
  cv::Mat filled(const std::vector<glm::dvec2>& poly) const {
    cv::Mat m(size_, CV_8U, cv::Scalar(0));
    std::vector<cv::Point> pts;
    for (const auto& p : poly) {
      const cv::Point2f c = toCell(p);
      pts.emplace_back(static_cast<int>(std::lround(c.x)), static_cast<int>(std::lround(c.y)));
    }
    if (pts.size() >= 3) cv::fillPoly(m, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(255));
    return m;
  }
  cv::Mat box(glm::dvec2 lo, glm::dvec2 hi) const { return filled({lo, {hi.x, lo.y}, hi, {lo.x, hi.y}}); }
  /// A disc of radius mm, as a structuring element.
  cv::Mat disc(double mm) const {
    const int r = std::max(1, static_cast<int>(std::lround(mm * kPxPerMm)));
    return cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1});
  }
  /// The outline (mm) of the region's largest piece, a cell's staircase smoothed away.
  std::vector<glm::dvec2> outline(const cv::Mat& region) const {
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(region.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    if (contours.empty()) return {};
    const auto& big = *std::max_element(contours.begin(), contours.end(), [](const auto& a, const auto& b) {
      return cv::contourArea(a) < cv::contourArea(b);
    });
    std::vector<cv::Point> smooth;
    cv::approxPolyDP(big, smooth, 1.0, true);  // a cell
    std::vector<glm::dvec2> out;
    for (const auto& p : smooth) out.push_back(toMm(cv::Point2f(static_cast<float>(p.x), static_cast<float>(p.y))));
    return out;
  }

 private:
  static constexpr double kBorderMm = 2;  // room around the box, so that a region touching it has an outline
  glm::dvec2 lo_, hi_;
  cv::Size size_;
};

/// The polygon thinned to the points Douglas-Peucker keeps within tolerance mm (closed); kept
/// whole when that leaves fewer than 4 points.
std::vector<glm::dvec2> thinned(const std::vector<glm::dvec2>& poly, double tolerance) {
  if (tolerance <= 0) return poly;
  std::vector<cv::Point2f> in, out;
  for (const auto& p : poly) in.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
  cv::approxPolyDP(in, out, tolerance, true);
  if (out.size() < 4) return poly;
  std::vector<glm::dvec2> r;
  for (const auto& p : out) r.push_back({p.x, p.y});
  return r;
}

}  // namespace

const ModelPart& maskablePart(const ModelDatabase& db, const std::string& part) {
  std::string known;
  for (const auto& p : db.parts())
    if (p.normalized) {
      if (p.name == part) return p;
      known += (known.empty() ? "" : ", ") + p.name;
    }
  throw DataError("the model has no normalized part \"" + part + "\" to mask (it has " + known + ")");
}

std::optional<std::string> contourProblem(const PartContours& c) {
  if (c.inner.size() < 3 || c.outer.size() < 3)
    return "a contour needs at least 3 points (inner " + std::to_string(c.inner.size()) + ", outer " +
           std::to_string(c.outer.size()) + ")";
  for (const auto* poly : {&c.inner, &c.outer})
    for (const auto& p : *poly)
      if (!std::isfinite(p.x) || !std::isfinite(p.y)) return "a contour point is not a number";
  const std::vector<glm::dvec2> inner = c.innerCurve(), outer = c.outerCurve();  // what the mask is made of
  if (crossesItself(inner)) return "the inner contour crosses itself";
  if (crossesItself(outer)) return "the outer contour crosses itself";
  if (crossEachOther(inner, outer)) return "the inner contour crosses the outer one";
  for (const auto& p : inner)
    if (!inside(outer, p)) return "the inner contour leaves the outer one";
  return std::nullopt;
}

namespace {
std::vector<glm::dvec2>& contourOf(PartContours& c, MaskContour which) {
  return which == MaskContour::Inner ? c.inner : c.outer;
}
}  // namespace

PartContours movedPoint(const PartContours& c, MaskContour which, size_t index, glm::dvec2 to,
                        std::optional<double> mirrorAxisX) {
  PartContours out = c;
  std::vector<glm::dvec2>& poly = contourOf(out, which);
  if (index >= poly.size()) return out;
  if (mirrorAxisX) {
    const glm::dvec2 from = poly[index], mirrored(2 * *mirrorAxisX - from.x, from.y);
    size_t partner = index;
    double best = 1e300;
    for (size_t i = 0; i < poly.size(); ++i)
      if (const double d = glm::length(poly[i] - mirrored); d < best) best = d, partner = i;
    if (partner != index) poly[partner] = {2 * *mirrorAxisX - to.x, to.y};
  }
  poly[index] = to;
  return out;
}

PartContours insertedPoint(const PartContours& c, MaskContour which, size_t afterIndex, glm::dvec2 at) {
  PartContours out = c;
  std::vector<glm::dvec2>& poly = contourOf(out, which);
  poly.insert(poly.begin() + static_cast<std::ptrdiff_t>(std::min(afterIndex + 1, poly.size())), at);
  return out;
}

PartContours removedPoint(const PartContours& c, MaskContour which, size_t index) {
  PartContours out = c;
  std::vector<glm::dvec2>& poly = contourOf(out, which);
  if (index < poly.size()) poly.erase(poly.begin() + static_cast<std::ptrdiff_t>(index));
  return out;
}

PartContours movedContour(const PartContours& c, MaskContour which, glm::dvec2 by) {
  PartContours out = c;
  for (auto& p : contourOf(out, which)) p += by;
  return out;
}

PartContours scaledContour(const PartContours& c, MaskContour which, double factor) {
  PartContours out = c;
  std::vector<glm::dvec2>& poly = contourOf(out, which);
  if (poly.empty()) return out;
  glm::dvec2 centre(0.0);
  for (const auto& p : poly) centre += p;
  centre /= static_cast<double>(poly.size());
  for (auto& p : poly) p = centre + factor * (p - centre);
  return out;
}

cv::Mat partAlpha(const PartContours& contours, const PartView& view) {
  PartContours shifted = contours;
  for (auto& q : shifted.inner) q += view.offsetMm;
  for (auto& q : shifted.outer) q += view.offsetMm;
  return alphaMask(shifted, view);
}

std::vector<glm::dvec2> lipPoints(const ModelFrame& f, double centreX) {
  if (!std::isfinite(f.mouthWidthMm) || !std::isfinite(f.upperLipMm) || !std::isfinite(f.lowerLipMm) ||
      f.mouthWidthMm <= 0)
    return {};
  const double mid = 0.5 * (f.upperLipMm + f.lowerLipMm), half = 0.5 * f.mouthWidthMm;
  return {{centreX, f.upperLipMm}, {centreX, f.lowerLipMm}, {centreX - half, mid}, {centreX + half, mid}};
}

PartFeatures::PartFeatures(const PartView& view, const HeadModel* head) : view_(view) {
  if (view.part == parts::kMouth) {
    name_ = "lips";
    return;
  }
  const bool left = view.part == parts::kEyeLeft;
  if (!left && view.part != parts::kEyeRight)
    throw DataError("the model stores no feature points of the " + view.part + " (only lips and lids)");
  if (!head) throw DataError("the " + view.part + "'s lids are placed by the head model's eye corners: give the head");
  name_ = "lids";
  const glm::dvec3 a = head->landmarkPosition(left ? landmarks::kEyeLeftInner : landmarks::kEyeRightInner),
                   b = head->landmarkPosition(left ? landmarks::kEyeLeftOuter : landmarks::kEyeRightOuter),
                   c = head->landmarkPosition(left ? landmarks::kEyeLeftCentre : landmarks::kEyeRightCentre);
  cornerA_ = {a.x, a.y}, cornerB_ = {b.x, b.y}, centre_ = {c.x, c.y};
}

std::vector<glm::dvec2> PartFeatures::points(const ModelFrame& f) const {
  if (name_ == "lips") return lipPoints(f, view_.offsetMm.x);
  if (!std::isfinite(f.eyeHeightMm) || f.eyeHeightMm < 0) return {};
  const glm::dvec2 o = view_.offsetMm, half(0, 0.5 * f.eyeHeightMm);
  return {centre_ + half + o, centre_ - half + o, cornerA_ + o, cornerB_ + o};
}

std::string MaskCoverage::summary(const std::string& part) const {
  char b[240];
  if (checked == 0) {
    std::snprintf(b, sizeof b, "%s: no sample with its %s measured to check the mask against", part.c_str(),
                  feature.c_str());
  } else {
    std::snprintf(b, sizeof b, "%s: the mask cuts the %s of %zu of %lld samples", part.c_str(), feature.c_str(),
                  cutFrames.size(), static_cast<long long>(checked));
    if (outsideView > 0)
      std::snprintf(b + std::strlen(b), sizeof b - std::strlen(b),
                    " (%lld of them reach outside the part's view: no mask holds them)",
                    static_cast<long long>(outsideView));
  }
  return b;
}

MaskCoverage maskCoverage(const std::vector<ModelFrame>& frames, const cv::Mat& alpha, const PartFeatures& features,
                          double opaque) {
  MaskCoverage c;
  c.feature = features.name();
  const PartView& view = features.view();
  for (const auto& f : frames) {
    if (f.discarded) continue;
    const std::vector<glm::dvec2> lips = features.points(f);
    if (lips.empty()) continue;
    ++c.checked;
    bool cut = false, outside = false;
    for (const auto& p : lips) {
      const glm::dvec2 px = view.toPixel(p);
      const int x = static_cast<int>(std::floor(px.x)), y = static_cast<int>(std::floor(px.y));
      if (x < 0 || y < 0 || x >= alpha.cols || y >= alpha.rows)
        cut = outside = true;
      else if (alpha.at<float>(y, x) < opaque)
        cut = true;
    }
    if (cut) c.cutFrames.push_back(f.id);
    c.outsideView += outside;
  }
  return c;
}

bool MaskFitOptions::isValid(std::string* why) const {
  auto bad = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(marginMm >= 0 && marginMm <= 20)) return bad("the fit's margin must be within 0..20 mm");
  if (!(rampMm >= 0.5 && rampMm <= 40)) return bad("the fit's ramp must be within 0.5..40 mm");
  if (!(outlierSds == 0 || outlierSds >= 2))
    return bad("the fit's outlier limit must be 0 (off) or 2 robust SDs or more");
  if (!(simplifyMm >= 0 && simplifyMm <= 2)) return bad("the fit's simplification must be within 0..2 mm");
  return true;
}

PartContours fitMaskToSamples(const std::vector<ModelFrame>& frames, const PartFeatures& features,
                              const MaskFitOptions& o, const PartContours* around) {
  std::string why;
  if (!o.isValid(&why)) throw DataError(why);
  const PartView& view = features.view();
  // The feature points of each kind (upper, lower, corners); with outlierSds, one farther than
  // that many robust SDs from its kind's median on either axis is a mis-measured frame, left out.
  std::vector<std::vector<glm::dvec2>> kinds(4);
  for (const auto& f : frames)
    if (!f.discarded) {
      const std::vector<glm::dvec2> lips = features.points(f);
      for (size_t k = 0; k < lips.size(); ++k) kinds[k].push_back(lips[k]);
    }
  if (kinds[0].empty())
    throw DataError("no sample of the " + view.part + " has its " + features.name() + " measured to fit a mask to");
  std::vector<glm::dvec2> points;
  for (const auto& kind : kinds) {
    glm::dvec2 med, sd;
    for (int a = 0; a < 2; ++a) {
      std::vector<double> v;
      for (const auto& p : kind) v.push_back(p[a]);
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      med[a] = v[v.size() / 2];
      for (auto& x : v) x = std::abs(x - med[a]);
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      sd[a] = std::max(0.1, 1.4826 * v[v.size() / 2]);  // mm; a corner's x spread is tiny
    }
    for (const auto& p : kind)
      if (o.outlierSds == 0 ||
          (std::abs(p.x - med.x) <= o.outlierSds * sd.x && std::abs(p.y - med.y) <= o.outlierSds * sd.y))
        points.push_back(p);
  }
  // The fade ends half a pixel inside the view, so the inner contour stays a ramp further in: a
  // sample opaque up to the view's border would show its edge.
  const glm::dvec2 lo = view.toMm({0.5, view.height - 0.5}), hi = view.toMm({view.width - 0.5, 0.5});
  const glm::dvec2 in(kMinRampShare * o.rampMm + 1.0 / view.pxPerMm);
  // The regions on a fine grid over the view: the inner one the hull of the grown points joined
  // to the given mask's inner region (its shape kept where the features stay inside it), the
  // outer one the given outer region joined to what the inner grew by, grown by the ramp (the
  // given mask's fade kept where the inner did not move: a wider fade there would reach over the
  // chin's outline); each kept inside the view as above.
  const RegionGrid grid(lo, hi);
  cv::Mat inner = grid.filled(grownHull(points, o.marginMm)), outer;
  const cv::Mat given = around ? grid.filled(shifted(around->innerCurve(), view.offsetMm)) : cv::Mat();
  if (around) inner |= given;
  inner &= grid.box(lo + in, hi - in);
  cv::dilate(around ? cv::Mat(inner & ~given) : inner, outer, grid.disc(o.rampMm));
  if (around) outer |= grid.filled(shifted(around->outerCurve(), view.offsetMm)) | inner;
  outer &= grid.box(lo, hi);
  PartContours c{grid.outline(inner), grid.outline(outer), false};
  for (auto* poly : {&c.inner, &c.outer})
    for (auto& p : *poly) p -= view.offsetMm;
  // A few points on smooth curves, as a technician would draw them; the outlines' polygons if
  // the curves would not make a mask.
  PartContours thin{thinned(c.inner, o.simplifyMm), thinned(c.outer, o.simplifyMm), true};
  if (o.simplifyMm > 0 && !contourProblem(thin)) c = std::move(thin);
  if (const auto problem = contourProblem(c))
    throw DataError("the fitted mask does not fit the " + view.part + "'s view (" + *problem +
                    "): take a smaller margin or ramp");
  return c;
}

}  // namespace thead::core
