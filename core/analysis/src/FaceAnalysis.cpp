// One frame analysed (thesis §2.6.2-2.6.3): the face, its feature points, the mouth, the pose.
#include "thead/analysis/FaceAnalysis.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <map>
#include <mutex>
#include <numeric>
#include <set>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "AnalysisImage.h"
#include "LipOpening.h"
#include "thead/analysis/Posit.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/media/VideoReader.h"
#include "thead/session/Session.h"

namespace thead::core {

using detail::Blob;
using detail::blobs;
using detail::cascadeFace;
using detail::extremes;
using detail::motionBox;

namespace {

/// A frame whose face came from no colour region (tracking box, cascade, motion) is found only
/// where every pose feature's kernel matched at least this well.
constexpr double kNoColourMinNcc = 0.7;

/// The rows a mouth can take, above and below where the person's layout puts its centre, in
/// inner eye-corner distances: a wide-open mouth reaches about 0.4 either way; the nostrils sit
/// about 0.9 above. Defaults 0.5 and 0.8.
constexpr double kMouthBandAbove = 0.5;
constexpr double kMouthBandBelow = 0.8;
/// The rows a mouth's corners take about the same centre (the corners move little as the jaw
/// drops), in inner eye-corner distances. Defaults 0.3 and 0.4.
constexpr double kCornerBandAbove = 0.3;
constexpr double kCornerBandBelow = 0.4;

}  // namespace

/// The lips and the opening between them down the mouth's midline (three columns around cx):
/// the inner edges and the opening by measureLipOpening (LipOpening.h: darker than the lips
/// beside it, or teeth, between an upper and a lower lip; a closed mouth's line is not dark
/// enough), the outer edges at the lip's border (detail::lipOuterEdge: half-way in redness from
/// the lip to the skin, looked for around the rows of lip colour -- the lip mask, or the lips'
/// hue -- reaching up and down from the opening). The scan spans the lip mask's extent and the
/// corner axis +- 0.4 of the mouth width, since the mask can miss a thin upper lip in shadow when
/// the mouth opens.
/// The inner edges move apart by edgeOffsetPx each (the talent's marks) where the lips are
/// apart. Sets the outer and inner lip midpoints and the opening (0 for closed lips).
template <typename Set>
void measureMidline(const cv::Mat& bgr, const cv::Mat& mouth, const cv::Rect& box, int cx, double axis, double width,
                    double edgeOffsetPx, Set&& set, double& heightPx) {
  int y0 = box.y, y1 = box.y + box.height - 1;
  y0 = std::clamp(std::min(y0, static_cast<int>(std::floor(axis - 0.4 * width))), 0, bgr.rows - 1);
  y1 = std::clamp(std::max(y1, static_cast<int>(std::ceil(axis + 0.4 * width))), 0, bgr.rows - 1);
  const int n = y1 - y0 + 1;
  if (n < 3) return;
  std::vector<double> lum(n), sat(n), gr(n);
  std::vector<char> inMask(n);
  double lipLum = 0, lipGr = 0;
  int lipCount = 0;
  for (int k = 0; k < n; ++k) {
    const int y = y0 + k;
    double L = 0, S = 0, G = 0;
    int m = 0;
    for (int dx = -1; dx <= 1; ++dx) {
      const int x = std::clamp(cx + dx, 0, bgr.cols - 1);
      const cv::Vec3b& p = bgr.at<cv::Vec3b>(y, x);
      const double mx = std::max({p[0], p[1], p[2]}), mn = std::min({p[0], p[1], p[2]});
      L += (mx + mn) / 2 / 3;
      S += (mx > 0 ? (mx - mn) / mx : 0) / 3;
      G += (p[2] > 0 ? static_cast<double>(p[1]) / p[2] : 1.0) / 3;
      if (mouth.at<uchar>(y, x)) {
        ++m;
        lipLum += (mx + mn) / 2, lipGr += p[2] > 0 ? static_cast<double>(p[1]) / p[2] : 1.0, ++lipCount;
      }
    }
    lum[k] = L, sat[k] = S, gr[k] = G, inMask[k] = m >= 2;
  }
  if (!lipCount) return;
  lipLum /= lipCount, lipGr /= lipCount;
  auto lipRow = [&](int k) {
    return inMask[k] || (std::abs(gr[k] - lipGr) < 0.06 && sat[k] > 0.35 && lum[k] >= 0.8 * lipLum);
  };
  auto lipWithin = [&](int from, int step) {
    for (int k = from, i = 0; i < 3 && k >= 0 && k < n; k += step, ++i)
      if (lipRow(k)) return k;
    return -1;
  };
  const detail::LipOpening inner = detail::measureLipOpening(bgr, cx, axis, width);
  if (!inner.valid) return;
  const int bestA = std::clamp(inner.runBegin - y0, 0, n - 1), bestB = std::clamp(inner.runEnd - y0, 0, n - 1);
  // The outer edges: the lip rows reaching up and down from the opening (one-row gaps allowed);
  // where no lip row borders it, the lip mask's extent.
  auto reach = [&](int from, int step, int fallback) {
    int k = lipWithin(from, step);
    if (k < 0) return fallback;
    while (k + step >= 0 && k + step < n &&
           (lipRow(k + step) || (k + 2 * step >= 0 && k + 2 * step < n && lipRow(k + 2 * step))))
      k += lipRow(k + step) ? step : 2 * step;
    return k;
  };
  const int top = reach(bestA - 1, -1, std::clamp(box.y - y0, 0, n - 1));
  const int bottom = reach(bestB + 1, 1, std::clamp(box.y + box.height - 1 - y0, 0, n - 1));
  // Each outer edge at the lip's border (half-way in redness between lip and skin) where the
  // midline shows one, else half a row past the last lip row.
  std::vector<double> red(n);
  detail::LipHighlight light{lum, std::vector<char>(n), lipLum};
  for (int k = 0; k < n; ++k) red[k] = 1 - gr[k], light.lipColour[k] = lipRow(k);
  const double upperEdge = detail::lipOuterEdge(red, std::max(bestA - 1, top), top, -1, light);
  const double lowerEdge = detail::lipOuterEdge(red, std::min(bestB + 1, bottom), bottom, 1, light);
  set("upper-lip-outer", {static_cast<double>(cx), y0 + (std::isfinite(upperEdge) ? upperEdge : top - 0.5)});
  set("lower-lip-outer", {static_cast<double>(cx), y0 + (std::isfinite(lowerEdge) ? lowerEdge : bottom + 0.5)});
  // The talent's marked edges (FaceModel::lipEdgeOffsetPx) where the lips are apart.
  const double shift = inner.openingPx > 0 ? std::max(edgeOffsetPx, -0.5 * inner.openingPx) : 0.0;
  set("upper-lip", {static_cast<double>(cx), inner.upper - shift});
  set("lower-lip", {static_cast<double>(cx), inner.lower + shift});
  heightPx = inner.openingPx + 2 * shift;
}

/// The distance between the eye centres in the person's layout, in inner eye-corner distances.
double layoutEyeSpan(const FaceModel& model) {
  glm::dvec2 lc = 0.5 * (model.expected("eye-left-outer", {0, 0}, 1) + model.expected("eye-left-inner", {0, 0}, 1));
  glm::dvec2 rc = 0.5 * (model.expected("eye-right-outer", {0, 0}, 1) + model.expected("eye-right-inner", {0, 0}, 1));
  return glm::length(lc - rc);
}

/// The pair of regions that best fits an eye pair (Eq. 2-5): about level, their centres
/// modelSpan apart, of similar areas, plus bonus(a, b). left is the talent's left eye (the
/// viewer's right); both null when no pair is level enough.
struct EyePair {
  const Blob *left = nullptr, *right = nullptr;
  double score = -1e9;
};
template <typename Bonus>
EyePair bestEyePair(const std::vector<Blob>& bs, double modelSpan, Bonus&& bonus) {
  EyePair best;
  if (!(modelSpan > 0)) return best;
  for (const auto& a : bs)
    for (const auto& b : bs) {
      if (&a == &b || a.centroid.x >= b.centroid.x) continue;  // a is the viewer's left: the talent's right eye
      const double dx = b.centroid.x - a.centroid.x, dy = std::abs(b.centroid.y - a.centroid.y);
      if (dy > 0.3 * dx) continue;
      double score = 1 - std::abs(glm::length(b.centroid - a.centroid) - modelSpan) / modelSpan;
      score += 1 - std::abs(a.area - b.area) / static_cast<double>(std::max(a.area, b.area));
      score += bonus(a, b);
      if (score > best.score) best = {&b, &a, score};
    }
  return best;
}

/// The shape/texture filter's eye pair (§2.6.2, one more candidate source): the pair of its
/// components in the upper face that best fits the layout's eye distance (Eq. 2-5) and each
/// other's size; the four corners (talent's right outer, right inner, left inner, left outer)
/// at the components' ends. False when the model has no tuned filter or no pair fits.
bool shapeEyePair(const cv::Mat& bgr, const cv::Rect& faceBox, const FaceModel& model, double expectD,
                  glm::dvec2 corners[4]) {
  if (!(model.shapeScan.bestScore > 0) || faceBox.area() == 0) return false;
  const cv::Rect upper(faceBox.x, faceBox.y, faceBox.width, faceBox.height * 3 / 5);
  cv::Mat bin = shapeFilter(bgr, model.shapeScan.best, upper);
  cv::Mat labels;
  std::vector<Blob> bs = blobs(bin, labels, 3);
  const EyePair p = bestEyePair(bs, layoutEyeSpan(model) * expectD, [](const Blob&, const Blob&) { return 0.0; });
  if (!p.left || p.score < 1.5) return false;
  const Blob *l = p.left, *r = p.right;
  auto [rl, rr] = extremes(labels, *r);
  auto [ll, lr] = extremes(labels, *l);
  corners[0] = rl, corners[1] = rr, corners[2] = ll, corners[3] = lr;
  return true;
}

/// Tracking through blinks: an eye corner whose best kernel match is below kRigidTrustNcc and
/// that moved since the last frame otherwise than the nostrils (the head) by more than
/// max(kRigidJump x the inner eye-corner distance, kRigidJumpPx) has slid onto a closing lid;
/// it is held, moved with the nostrils. Chosen on the virtual talent (blinks with known truth)
/// and GRID s1 (docs/analysis.md).
constexpr double kRigidJump = 0.05;
constexpr double kRigidJumpPx = 2.0;
constexpr double kRigidTrustNcc = 0.75;

namespace {

/// Buffers kept between frames (per thread): fresh full-frame images each frame cost more in
/// page faults than the analysis itself.
struct Workspace {
  cv::Mat skin, lip, face, labels, inFace, holes, roi, holeLabels, holeFull, grey, fl, lipLabels, mouth, ml, tmp;
};

/// One frame's analysis in progress: its inputs, what the stages have found so far, the result.
struct FrameAnalysis {
  FrameAnalysis(const cv::Mat& bgr_, const FaceModel& model_, const FaceFrame* previous_, Workspace& ws_)
      : bgr(bgr_), model(model_), previous(previous_), ws(ws_), names(analysisPointNames()) {
    out.points.assign(names.size(), glm::dvec2(std::nan(""), std::nan("")));
    tracking = previous && previous->found && previous->points.size() == names.size();
  }

  const cv::Mat& bgr;
  const FaceModel& model;
  const FaceFrame* previous;
  Workspace& ws;
  const std::vector<std::string>& names;
  FaceFrame out;
  bool tracking = false;    // the last frame was found: its points are starting points
  bool colourFace = false;  // the face is a region of the person's colours
  Blob faceBlob;
  std::vector<Blob> inner;                      // the holes of the face region, in frame coordinates
  const Blob *eyeL = nullptr, *eyeR = nullptr;  // the holes taken for the eyes (null: found otherwise)
  glm::dvec2 mid{0.0};                          // between the inner eye corners, px
  double d = 0;                                 // the inner eye-corner distance, px
  cv::Rect mouthBox;                            // the lip regions' box (ws.mouth holds them)
  // The similarity (complex: z = s (w - wc) + zc) that maps the layout onto the six pose points.
  std::complex<double> layoutS{0.0}, layoutWc{0.0}, layoutZc{0.0};

  size_t indexOf(const std::string& n) const { return std::find(names.begin(), names.end(), n) - names.begin(); }
  void set(const std::string& n, glm::dvec2 p) { out.points[indexOf(n)] = p; }
  /// A hole's extreme points (holeFull holds the holes' labels at their places in the frame).
  std::pair<glm::dvec2, glm::dvec2> ends(const Blob& b) const { return extremes(ws.holeFull, b); }
};

/// 1. The face: the largest region of skin or lip colour. Without one (light far off the
/// training's, a grey frame): the box of the last frame's points when tracking, else OpenCV's
/// face cascade, else the motion since the last frame; the kernels (luminance) can still find
/// the points. False (flag kNoFace) when there is none.
bool findFace(FrameAnalysis& a, const cv::Mat* previousBgr) {
  Workspace& ws = a.ws;
  a.model.skin.mask(a.bgr, ws.skin);
  a.model.lips.mask(a.bgr, ws.lip);
  cv::bitwise_or(ws.skin, ws.lip, ws.face);
  cv::morphologyEx(ws.face, ws.face, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3}));
  auto faces = blobs(ws.face, ws.labels, 200);
  a.out.flags = 0;
  a.colourFace = !faces.empty();
  if (a.colourFace) {
    a.faceBlob =
        *std::max_element(faces.begin(), faces.end(), [](const Blob& x, const Blob& y) { return x.area < y.area; });
    return true;
  }
  cv::Rect box;
  const cv::Rect frame(0, 0, a.bgr.cols, a.bgr.rows);
  if (a.tracking) {
    const FaceFrame* previous = a.previous;
    cv::Rect2d r;
    for (const auto& p : previous->points)
      if (!std::isnan(p.x)) r = r.empty() ? cv::Rect2d(p.x, p.y, 1, 1) : (r | cv::Rect2d(p.x, p.y, 1, 1));
    const double m = 0.6 * glm::length(previous->points[1] - previous->points[2]);
    box = cv::Rect(cv::Rect2d(r.x - m, r.y - m, r.width + 2 * m, r.height + 2 * m)) & frame;
  } else if (cascadeFace(a.model, ws.grey, box)) {
    a.out.flags |= face_flags::kCascadeFace;
  } else if (previousBgr && motionBox(*previousBgr, ws.grey, box)) {
    a.out.flags |= face_flags::kMotionFace;
  } else {
    a.out.flags = face_flags::kNoFace;
    return false;
  }
  a.faceBlob = Blob{box, 0, glm::dvec2(box.x + 0.5 * box.width, box.y + 0.5 * box.height), -1};  // no pixels
  return true;
}

/// 2. The holes of the face region: eyes, brows, nostrils, the mouth opening.
void findHoles(FrameAnalysis& a) {
  Workspace& ws = a.ws;
  const Blob& face = a.faceBlob;
  cv::compare(ws.labels, face.label, ws.inFace, cv::CMP_EQ);
  cv::bitwise_not(ws.inFace, ws.holes);
  ws.holes(face.box).copyTo(ws.roi);
  auto hs = blobs(ws.roi, ws.holeLabels, 4);
  for (auto b : hs) {
    if (b.box.x == 0 || b.box.y == 0 || b.box.x + b.box.width >= face.box.width ||
        b.box.y + b.box.height >= face.box.height)
      continue;
    b.box.x += face.box.x, b.box.y += face.box.y;
    b.centroid += glm::dvec2(face.box.x, face.box.y);
    a.inner.push_back(b);
  }
  ws.holeFull.create(a.bgr.size(), CV_32S);
  ws.holeFull.setTo(0);
  ws.holeLabels.copyTo(ws.holeFull(face.box));
}

/// Without a last frame: the inner eye-corner kernels searched over the upper part of the face
/// (more reliable than the colour analysis's eye pair, which may take the brows at low
/// resolution). True when both matched, apart as the layout says.
bool eyeCornersByKernels(FrameAnalysis& a) {
  const FaceModel& model = a.model;
  const cv::Rect upper(a.faceBlob.box.x, a.faceBlob.box.y, a.faceBlob.box.width, a.faceBlob.box.height * 3 / 5);
  glm::dvec2 found2[2];
  double ncc[2] = {-2, -2};
  const char* inner2[2] = {"eye-left-inner", "eye-right-inner"};
  for (int e = 0; e < 2; ++e)
    for (const auto& k : model.kernels) {
      if (k.point != inner2[e] || upper.width <= k.patch.cols || upper.height <= k.patch.rows) continue;
      cv::Mat res;
      cv::matchTemplate(a.ws.fl(upper), k.patch, res, cv::TM_CCOEFF_NORMED);
      double mx;
      cv::Point at;
      cv::minMaxLoc(res, nullptr, &mx, nullptr, &at);
      if (mx > ncc[e]) ncc[e] = mx, found2[e] = glm::dvec2(upper.x + at.x, upper.y + at.y) + k.offset;
    }
  const double dist = glm::length(found2[0] - found2[1]);
  if (!(ncc[0] > 0.5 && ncc[1] > 0.5 && std::abs(dist - model.innerEyeDistancePx) < 0.3 * model.innerEyeDistancePx))
    return false;
  a.mid = 0.5 * (found2[0] + found2[1]);
  a.d = dist;
  for (const char* n : {"eye-left-outer", "eye-right-outer"}) a.set(n, model.expected(n, a.mid, a.d));
  a.set("eye-left-inner", found2[0]);
  a.set("eye-right-inner", found2[1]);
  a.eyeL = a.eyeR = nullptr;
  return true;
}

/// 3. The eyes: the pair of holes that best fits the head model (Eq. 2-5), with the eye's
/// bright sclera; without a last frame the kernels first, the shape/texture filter last; when
/// tracking, the last frame's where the colour analysis disagrees. Sets mid and d. False (flag
/// kFeatureLost) when nothing found them.
bool findEyes(FrameAnalysis& a, double expectD) {
  const FaceModel& model = a.model;
  const FaceFrame* previous = a.previous;
  Workspace& ws = a.ws;
  const double skinLum = cv::mean(ws.grey, ws.skin)[0];
  std::map<const Blob*, double> brightest;  // each hole's brightest pixel, computed once
  for (const auto& h : a.inner) {
    double mx = 0;
    cv::minMaxLoc(ws.grey(h.box), nullptr, &mx);
    brightest[&h] = mx;
  }
  // Eye centres are about 2.2 inner-corner distances apart: the model's layout says.
  const EyePair pair = bestEyePair(a.inner, layoutEyeSpan(model) * expectD, [&](const Blob& x, const Blob& y) {
    return brightest[&x] > skinLum && brightest[&y] > skinLum ? 1.0 : 0.0;  // sclera
  });
  a.eyeL = pair.left, a.eyeR = pair.right;
  bool eyesFound = a.eyeL && pair.score >= 1.5;
  if (!a.tracking && !model.kernels.empty()) {
    // The colour pair stays when the kernels find nothing.
    const bool colourPair = eyesFound;
    eyesFound = eyeCornersByKernels(a) || colourPair;
  }
  if (!eyesFound && !a.tracking) {
    // Neither the colour analysis nor the kernels: the shape/texture filter's components.
    glm::dvec2 c[4];
    if (shapeEyePair(a.bgr, a.faceBlob.box, model, expectD, c)) {
      a.set("eye-right-outer", c[0]);
      a.set("eye-right-inner", c[1]);
      a.set("eye-left-inner", c[2]);
      a.set("eye-left-outer", c[3]);
      a.mid = 0.5 * (c[1] + c[2]);
      a.d = glm::length(c[2] - c[1]);
      eyesFound = true;
      a.eyeL = a.eyeR = nullptr;
      a.out.flags |= face_flags::kShapeEyes;
    }
  }
  if (!eyesFound && !a.tracking) {
    a.out.flags |= face_flags::kFeatureLost;
    return false;
  }
  if (eyesFound && a.eyeL) {
    auto [rl, rr] = a.ends(*a.eyeR);  // viewer's left eye = the talent's right: outer corner at the left
    auto [ll, lr] = a.ends(*a.eyeL);
    a.set("eye-right-outer", rl);
    a.set("eye-right-inner", rr);
    a.set("eye-left-inner", ll);
    a.set("eye-left-outer", lr);
    a.mid = 0.5 * (rr + ll);
    a.d = glm::length(ll - rr);
  } else if (!eyesFound) {
    // Lost in the colour analysis: start from the last frame's points.
    for (size_t i = 0; i < 4; ++i) a.out.points[i] = previous->points[i];
    a.mid = 0.5 * (previous->points[1] + previous->points[2]);
    a.d = glm::length(previous->points[1] - previous->points[2]);
  }
  if (eyesFound && a.tracking) {
    // The colour analysis may take brows or shadows for eyes: trust the tracked eyes when the
    // two disagree by more than a fifth of the eye distance.
    const glm::dvec2 pm = 0.5 * (previous->points[1] + previous->points[2]);
    const double pd = glm::length(previous->points[1] - previous->points[2]);
    if (glm::length(a.mid - pm) > 0.2 * pd || std::abs(a.d - pd) > 0.2 * pd) {
      for (size_t i = 0; i < 4; ++i) a.out.points[i] = previous->points[i];
      a.mid = pm;
      a.d = pd;
    }
  }
  return true;
}

/// 4. Nostrils: the holes nearest their places in the head model.
void findNostrils(FrameAnalysis& a) {
  for (const char* n : {"nostril-left", "nostril-right"}) {
    const glm::dvec2 e = a.model.expected(n, a.mid, a.d);
    const Blob* best = nullptr;
    for (const auto& b : a.inner)
      if (&b != a.eyeL && &b != a.eyeR && glm::length(b.centroid - e) < 0.35 * a.d &&
          (!best || glm::length(b.centroid - e) < glm::length(best->centroid - e)))
        best = &b;
    if (best) a.set(n, best->centroid);
  }
}

/// 5. Brows: the largest holes above the eyes.
void findBrows(FrameAnalysis& a) {
  for (int side : {1, -1}) {
    const char* inName = side > 0 ? "brow-left-inner" : "brow-right-inner";
    const char* outName = side > 0 ? "brow-left-outer" : "brow-right-outer";
    const glm::dvec2 e = 0.5 * (a.model.expected(inName, a.mid, a.d) + a.model.expected(outName, a.mid, a.d));
    const Blob* best = nullptr;
    for (const auto& b : a.inner)
      if (&b != a.eyeL && &b != a.eyeR && glm::length(b.centroid - e) < 0.4 * a.d && (!best || b.area > best->area))
        best = &b;
    if (!best) continue;
    auto [l, r] = a.ends(*best);
    // The left brow (the viewer's right) starts at its inner end; the right one at its outer.
    a.set(side > 0 ? inName : outName, l);
    a.set(side > 0 ? outName : inName, r);
  }
}

void measureMouthMidline(FrameAnalysis& a);

/// 6. The mouth: the lip region nearest its place; corners at its ends; the inner contour from
/// the non-lip run across the middle. Flag kMouthLost when there is none.
void findMouth(FrameAnalysis& a) {
  Workspace& ws = a.ws;
  const double d = a.d;
  const glm::dvec2 e = 0.5 * (a.model.expected("mouth-left", a.mid, d) + a.model.expected("mouth-right", a.mid, d));
  auto ls = blobs(ws.lip, ws.lipLabels, 10);
  const Blob* best = nullptr;
  for (const auto& b : ls)
    if (glm::length(b.centroid - e) < 0.8 * d && (!best || b.area > best->area)) best = &b;
  if (!best) {
    a.out.flags |= face_flags::kMouthLost;
    return;
  }
  // Lips may part into an upper and a lower region: take every lip region near the best.
  ws.mouth.create(ws.lip.size(), CV_8U);
  ws.mouth.setTo(0);
  cv::Rect box = best->box;
  for (const auto& b : ls)
    if (glm::length(b.centroid - best->centroid) < 0.5 * d) {
      cv::compare(ws.lipLabels, b.label, ws.tmp, cv::CMP_EQ);
      ws.mouth.setTo(255, ws.tmp);
      box |= b.box;
    }
  // Only the rows a mouth can take around where this person's mouth sits: a nose of the lips'
  // hue (a reddish tip or nostrils) joined to the lips must not give the corners.
  auto band = [&](double above, double below) {
    return std::pair{std::max(0, static_cast<int>(std::floor(e.y - above * d))),
                     std::min(ws.mouth.rows - 1, static_cast<int>(std::ceil(e.y + below * d)))};
  };
  const auto [bandTop, bandBottom] = band(kMouthBandAbove, kMouthBandBelow);
  if (bandTop > 0) ws.mouth.rowRange(0, std::min(bandTop, ws.mouth.rows)).setTo(0);
  if (bandBottom + 1 < ws.mouth.rows) ws.mouth.rowRange(bandBottom + 1, ws.mouth.rows).setTo(0);
  box = cv::boundingRect(ws.mouth);
  if (box.area() == 0) {
    a.out.flags |= face_flags::kMouthLost;
    return;
  }
  // The corners: the lips' ends in the rows a mouth's corners take (the lip colour can reach up
  // a cheek's fold beside the mouth), else in the whole band; extremes() reads only the box.
  const auto [cornerTop, cornerBottom] = band(kCornerBandAbove, kCornerBandBelow);
  cv::Rect cornerBox;
  if (cornerTop <= cornerBottom)
    cornerBox = cv::boundingRect(ws.mouth.rowRange(cornerTop, cornerBottom + 1)) + cv::Point(0, cornerTop);
  Blob all{cornerBox.area() > 0 ? cornerBox : box, 0, best->centroid, 255};
  ws.mouth.convertTo(ws.ml, CV_32S);
  auto [l, r] = extremes(ws.ml, all);
  // Each corner at the end of the line where the lips meet (the colour can stop short of it).
  const double cx = 0.5 * (l.x + r.x), width = glm::length(r - l);
  const cv::Point2d le = detail::lipLineEnd(a.bgr, {l.x, l.y}, cx, width);
  const cv::Point2d re = detail::lipLineEnd(a.bgr, {r.x, r.y}, cx, width);
  l = {le.x, le.y}, r = {re.x, re.y};
  a.set("mouth-right", l);  // viewer's left = the talent's right
  a.set("mouth-left", r);
  a.out.mouthWidthPx = glm::length(r - l);
  a.mouthBox = box;
  measureMouthMidline(a);
}

/// The lip midpoints and the opening on the midline between the mouth corners (again after
/// the correlation refinement moved the corners).
void measureMouthMidline(FrameAnalysis& a) {
  const glm::dvec2 l = a.out.points[a.indexOf("mouth-right")], r = a.out.points[a.indexOf("mouth-left")];
  if (std::isnan(l.x) || std::isnan(r.x) || a.mouthBox.area() == 0) return;
  a.out.mouthWidthPx = glm::length(r - l);
  const int cx = static_cast<int>(std::lround(0.5 * (l.x + r.x)));
  auto set = [&](const std::string& n, glm::dvec2 p) { a.set(n, p); };
  measureMidline(a.bgr, a.ws.mouth, a.mouthBox, cx, 0.5 * (l.y + r.y), a.out.mouthWidthPx, a.model.lipEdgeOffsetPx, set,
                 a.out.mouthHeightPx);
}

/// 7. Correlation refinement (§2.6.2, high-accuracy feature points): each eye corner, nostril
/// and brow end with kernels is searched around its coarse position (the colour analysis, or
/// the last frame, or the layout) by normalized cross-correlation of luminance -- mean-removed
/// and normalized, so robust to lighting as the thesis's high-pass filter is -- with the peak
/// refined to sub-pixel by a parabola in x and in y. Sets the confidence (the worst match).
void refineByCorrelation(FrameAnalysis& a) {
  const FaceModel& model = a.model;
  const FaceFrame* previous = a.previous;
  const auto& names = a.names;
  const double d = a.d;
  const bool tracking = a.tracking;
  FaceFrame& out = a.out;
  double worst = 1;
  std::vector<size_t> held;                     // points held from the last frame
  std::vector<double> nccOf(names.size(), -2);  // each point's best match
  glm::dvec2 nostrilMove[2];                    // displacement since the last frame of the nostrils matched well
  int movedCount = 0;
  for (size_t i = 0; i < names.size(); ++i) {
    const std::string& n = names[i];
    if (n.find("lip") != std::string::npos) continue;  // the lip midpoints: colour only
    const bool corner = n.rfind("mouth", 0) == 0;      // mouth corners: kernels only where they match well
    if (corner && std::isnan(out.points[i].x)) continue;
    // Start points: the colour analysis (or the layout) and, when tracking, the last frame's
    // point; the better match wins, so tracking neither drifts nor loses a feature the colour
    // analysis misses.
    std::vector<glm::dvec2> starts;
    glm::dvec2 c = out.points[i];
    if (std::isnan(c.x)) c = model.expected(n, a.mid, d);
    starts.push_back(c);
    if (tracking && !std::isnan(previous->points[i].x) && glm::length(previous->points[i] - c) > 1.0)
      starts.push_back(previous->points[i]);
    // Between frames a feature moves little; without a last frame the colour result may be off more.
    const int radius = std::max(3, static_cast<int>(std::lround((tracking ? 0.15 : 0.35) * d)));
    // Mouth corners: of the kernels cut from the recording, only the one cut at the mouth
    // shape nearest this frame's (as the colour analysis measured it; thesis Fig. 2.23).
    const FaceModel::Kernel* shaped = nullptr;
    if (corner) {
      const glm::dvec2 shape(out.mouthWidthPx / d, out.mouthHeightPx / d);
      double bestDist = 1e18;
      for (const auto& k : model.kernels)
        if (k.point == n && k.recorded() && glm::length(k.shape - shape) < bestDist)
          bestDist = glm::length(k.shape - shape), shaped = &k;
    }
    double bestNcc = -2;
    glm::dvec2 bestPos = c;
    for (const glm::dvec2& start : starts)
      for (const auto& k : model.kernels) {
        if (k.point != n || (corner && k.recorded() && &k != shaped)) continue;
        KernelMatch km = matchKernel(a.ws.fl, k, start, radius);
        if (km.ncc > bestNcc) bestNcc = km.ncc, bestPos = km.point;
      }
    nccOf[i] = bestNcc;
    if (corner) {
      if (bestNcc > 0.8) out.points[i] = bestPos;
      continue;
    }
    if (bestNcc > -2) {
      if (bestNcc < 0.25) {
        // Nothing like the feature here (a blink hides the eye corners): hold the last frame's
        // point when tracking, at a low confidence; otherwise the point is lost.
        out.points[i] = tracking ? previous->points[i] : glm::dvec2(std::nan(""), std::nan(""));
        worst = std::min(worst, 0.25);
        if (tracking) out.flags |= face_flags::kHeld, held.push_back(i);
      } else {
        if (tracking && bestNcc >= 0.6 && n.rfind("nostril", 0) == 0 && !std::isnan(previous->points[i].x) &&
            movedCount < 2)
          nostrilMove[movedCount++] = bestPos - previous->points[i];
        out.points[i] = bestPos;
        if (std::find(poseFeatures().begin(), poseFeatures().end(), n) != poseFeatures().end())
          worst = std::min(worst, bestNcc);
      }
    }
  }
  // The nostrils matched well say how the head moved since the last frame. An eye corner
  // matched weakly that moved otherwise (kRigidJump, kRigidJumpPx) slid onto a closing lid:
  // it is held too. Held points move with the head.
  if (movedCount == 2 && glm::length(nostrilMove[0] - nostrilMove[1]) < 0.05 * d) {
    const glm::dvec2 head = 0.5 * (nostrilMove[0] + nostrilMove[1]);
    for (size_t i = 0; i < 4; ++i) {  // the eye corners come first in names
      if (std::find(held.begin(), held.end(), i) != held.end() || std::isnan(previous->points[i].x) ||
          nccOf[i] >= kRigidTrustNcc)
        continue;
      if (glm::length(out.points[i] - previous->points[i] - head) > std::max(kRigidJump * d, kRigidJumpPx)) {
        out.points[i] = previous->points[i];
        held.push_back(i);
        out.flags |= face_flags::kHeld;
        worst = std::min(worst, 0.25);
      }
    }
    for (size_t i : held) out.points[i] += head;
  }
  out.confidence = worst;
}

/// The pose features' points (poseFeatures() order) into img; false (flag kFeatureLost) when
/// one is missing.
bool posePoints(FrameAnalysis& a, std::vector<glm::dvec2>& img) {
  for (const auto& n : poseFeatures()) {
    const glm::dvec2 p = a.out.points[a.indexOf(n)];
    if (std::isnan(p.x)) {
      a.out.flags |= face_flags::kFeatureLost;
      return false;
    }
    img.push_back(p);
  }
  return true;
}

/// Plausibility: the six points must look like this person's face -- a similarity transform of
/// the trained layout fits them within a fifth of the eye distance (or, for a pitched or turned
/// head, an affine map of limited distortion within 0.15 of it). False (flag kNotThisFace)
/// otherwise; lowers the confidence by the fit.
bool fitsLayout(FrameAnalysis& a, const std::vector<glm::dvec2>& img) {
  std::vector<std::complex<double>> z, w;
  for (size_t i = 0; i < img.size(); ++i) {
    glm::dvec2 l = a.model.expected(poseFeatures()[i], {0, 0}, 1);
    z.emplace_back(img[i].x, img[i].y);
    w.emplace_back(l.x, l.y);
  }
  std::complex<double> zc(0), wc(0);
  for (size_t i = 0; i < z.size(); ++i) zc += z[i] / 6.0, wc += w[i] / 6.0;
  std::complex<double> num(0);
  double den = 0;
  for (size_t i = 0; i < z.size(); ++i) num += std::conj(w[i] - wc) * (z[i] - zc), den += std::norm(w[i] - wc);
  std::complex<double> s = den > 0 ? num / den : std::complex<double>(0);
  a.layoutS = s, a.layoutWc = wc, a.layoutZc = zc;
  double worstFit = 0;
  for (size_t i = 0; i < z.size(); ++i) worstFit = std::max(worstFit, std::abs(s * (w[i] - wc) + zc - z[i]));
  // A head pitched or turned foreshortens the layout: the nostrils come nearer the eyes (or go
  // further) than a similarity allows. Second chance: an affine fit whose two axes keep their
  // scale ratio within what +-30 degrees of pitch and yaw make of a face (0.6..1.6, the nose
  // standing out of the eye plane) and stay near perpendicular, fitting within a tenth of the
  // eye distance.
  if (std::abs(s) > 2 && worstFit > 0.2 * std::abs(s)) {
    // Least squares of z = p * wx + q * wy + t over the centred points (complex p, q).
    double sxx = 0, sxy = 0, syy = 0;
    std::complex<double> bx(0), by(0);
    for (size_t i = 0; i < z.size(); ++i) {
      const std::complex<double> d = w[i] - wc, e = z[i] - zc;
      sxx += d.real() * d.real(), sxy += d.real() * d.imag(), syy += d.imag() * d.imag();
      bx += d.real() * e, by += d.imag() * e;
    }
    const double det = sxx * syy - sxy * sxy;
    if (det > 1e-12) {
      const std::complex<double> pcol = (syy * bx - sxy * by) / det, qcol = (sxx * by - sxy * bx) / det;
      const double sx = std::abs(pcol), sy = std::abs(qcol);
      const double cosAngle = std::abs((std::conj(pcol) * qcol).real()) / std::max(1e-9, sx * sy);
      double affineFit = 0;
      for (size_t i = 0; i < z.size(); ++i) {
        const std::complex<double> d = w[i] - wc;
        affineFit = std::max(affineFit, std::abs(pcol * d.real() + qcol * d.imag() + zc - z[i]));
      }
      const double ratio = sy / std::max(1e-9, sx);
      if (ratio > 0.6 && ratio < 1.6 && cosAngle < 0.35 && affineFit <= 0.15 * sx)
        worstFit = 0.2 * std::abs(s) * (0.5 + affineFit / (0.3 * sx));
    }
  }
  if (!(std::abs(s) > 2) || worstFit > 0.2 * std::abs(s)) {  // |s| is the eye distance
    a.out.flags |= face_flags::kNotThisFace;
    return false;
  }
  a.out.confidence = std::min(a.out.confidence, 1.0 - std::min(1.0, worstFit / (0.2 * std::abs(s))) * 0.5);
  return true;
}

/// The mouth must sit where this person's mouth sits: each corner within kMouthLayoutShare of the
/// eye distance of where the layout, mapped onto the six pose points, puts it (a smile moves a
/// corner a fifth of it, a pitched head the whole mouth a quarter). Otherwise the mouth's points
/// are not this face's lips (a lip colour that picks up the skin, a shadow): they are cleared and
/// the frame flagged kMouthLost | kMouthOffLayout -- a wrong mouth is never reported found.
constexpr double kMouthLayoutShare = 0.45;

void gateMouthByLayout(FrameAnalysis& a) {
  const double eyes = std::abs(a.layoutS);
  if (!(eyes > 2)) return;
  static const char* const kCorners[] = {"mouth-left", "mouth-right"};
  double worst = 0;
  for (const char* n : kCorners) {
    const glm::dvec2 p = a.out.points[a.indexOf(n)];
    if (std::isnan(p.x)) return;  // no mouth: already flagged lost
    const glm::dvec2 l = a.model.expected(n, {0, 0}, 1);
    const std::complex<double> q = a.layoutS * (std::complex<double>(l.x, l.y) - a.layoutWc) + a.layoutZc;
    worst = std::max(worst, glm::length(p - glm::dvec2(q.real(), q.imag())));
  }
  if (worst <= kMouthLayoutShare * eyes) return;
  a.out.flags |= face_flags::kMouthLost | face_flags::kMouthOffLayout;
  for (const char* n : {"mouth-left", "mouth-right", "upper-lip", "lower-lip", "upper-lip-outer", "lower-lip-outer"})
    a.out.points[a.indexOf(n)] = glm::dvec2(std::nan(""), std::nan(""));
  a.out.mouthWidthPx = a.out.mouthHeightPx = 0;
}

/// The head's pose must be a head's: POSIT reprojects the points within a fifth of the eye
/// distance (the 3D points are the generic model's or fitted to a frontal frame: their error
/// counts too) and no angle passes 30 degrees. False (flag kPoseImplausible) otherwise.
bool plausiblePose(FrameAnalysis& a, const PoseEstimate& pe, const std::vector<glm::dvec2>& img) {
  const double span = glm::length(img[1] - img[2]);
  const glm::dvec3 r = glm::abs(pe.pose.rotationDeg);
  if (pe.rmsErrorPx > 0.2 * span || std::max({r.x, r.y, r.z}) > 30) {
    a.out.flags |= face_flags::kPoseImplausible;
    return false;
  }
  return true;
}

/// The eyes' opening: the run of non-skin pixels (sclera, iris, lashes) across the middle of
/// each eye, perpendicular to its corners' axis; a closed lid is skin. Mean of both eyes, px.
double eyeOpeningPx(const cv::Mat& skin, const std::vector<glm::dvec2>& img) {
  const double reach = 0.35 * glm::length(img[1] - img[2]);
  double gap = 0;
  for (int e = 0; e < 2; ++e) {
    const glm::dvec2 a = img[2 * e], b = img[2 * e + 1], m = 0.5 * (a + b);
    glm::dvec2 u = b - a;
    u = glm::dvec2(-u.y, u.x) / std::max(1e-9, glm::length(u));
    auto isSkin = [&](glm::dvec2 q) {
      const int x = static_cast<int>(std::lround(q.x)), y = static_cast<int>(std::lround(q.y));
      return x < 0 || y < 0 || x >= skin.cols || y >= skin.rows || skin.at<uint8_t>(y, x) != 0;
    };
    if (isSkin(m)) continue;
    for (double side : {-1.0, 1.0}) {
      double t = 0.5;
      while (t < reach && !isSkin(m + side * t * u)) t += 0.5;
      gap += t - 0.25;
    }
  }
  return 0.5 * gap;
}

/// The frame is found: its confidence, and its measures in mm at the pose's depth.
void markFound(FrameAnalysis& a, const CameraIntrinsics& camera, const PoseEstimate& pe,
               const std::vector<glm::dvec2>& img) {
  FaceFrame& out = a.out;
  out.found = true;
  out.confidence =
      std::min(a.model.kernels.empty() ? 1.0 : out.confidence, std::clamp(1.0 - pe.rmsErrorPx / 3.0, 0.0, 1.0));
  const double mmPerPx = pe.pose.translationMm.z / camera.fx;
  out.mouthWidthMm = out.mouthWidthPx * mmPerPx;
  out.mouthHeightMm = out.mouthHeightPx * mmPerPx;
  out.eyeHeightMm = eyeOpeningPx(a.ws.skin, img) * mmPerPx;
}

}  // namespace

FaceFrame analyzeFrame(const cv::Mat& bgr, const FaceModel& model, const CameraIntrinsics& camera,
                       const FaceFrame* previous, const cv::Mat* previousBgr) {
  THEAD_ASSERT(bgr.type() == CV_8UC3, "frames are 8-bit BGR");
  thread_local Workspace ws;
  FrameAnalysis a(bgr, model, previous, ws);
  cv::cvtColor(bgr, ws.grey, cv::COLOR_BGR2GRAY);  // luminance, once a frame
  if (!findFace(a, previousBgr)) return a.out;
  findHoles(a);
  const double expectD =
      previous && previous->found ? glm::length(previous->points[1] - previous->points[2]) : model.innerEyeDistancePx;
  if (!model.kernels.empty()) ws.grey.convertTo(ws.fl, CV_32F);  // the kernels' luminance, once a frame
  if (!findEyes(a, expectD)) return a.out;
  if (!(a.d > 2)) return a.out;
  findNostrils(a);
  findBrows(a);
  findMouth(a);
  if (!model.kernels.empty()) {
    refineByCorrelation(a);
    measureMouthMidline(a);
  }
  // 8. The pose from the eye corners and nostrils, and the gates: the points must look like this
  // person's face and like a head, else the frame is not found (the points stay in the CSV for
  // inspection, with the reason in its flags).
  std::vector<glm::dvec2> img;
  if (!posePoints(a, img)) return a.out;
  a.out.skinBgr = skinReference(bgr, img);
  if (!fitsLayout(a, img)) return a.out;
  gateMouthByLayout(a);
  const PoseEstimate pe = estimatePosePosit(model.posePoints, img, camera);
  a.out.pose = pe.pose;
  if (!plausiblePose(a, pe, img)) return a.out;
  // Without the person's colours only the kernels vouch for the points: they must match well
  // (a grey, undecodable frame's noise otherwise passes the gates and is then tracked from).
  if (!a.colourFace && (model.kernels.empty() || a.out.confidence < kNoColourMinNcc)) {
    a.out.flags |= face_flags::kFeatureLost;
    return a.out;
  }
  markFound(a, camera, pe, img);
  return a.out;
}

}  // namespace thead::core
