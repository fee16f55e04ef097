// The model's alpha masks edited (thesis §2.3.3, Eq. 2-2): contours checked, saved as an undoable
// database edit, the renderer drawing with the new mask where it changed and nowhere else, a
// painted mask imported, the fit holding every sample's lips. On the apps' virtual-talent fixture.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "../apps/AppFixtures.h"
#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/database/ModelDatabase.h"
#include "thead/database/ModelMasks.h"
#include "thead/model/GenericHead.h"
#include "thead/player/MaskPreview.h"
#include "thead/player/TalkingHead.h"
#include "thead/samples/AlphaMask.h"

using namespace thead;
using namespace thead::core;
namespace fs = std::filesystem;

namespace {

constexpr int kUnchangedGrey = 2;    // grey levels a pixel may move where the mask did not (encoder-free render: 0)
constexpr int kWarpReachPx = 2;      // how far past the alpha's changed pixels the warp and its rounding reach
constexpr double kSeamSlack = 0.05;  // grey levels a pixel the fitted mask's mean seam may exceed the current one's
// GRID s1: samples inside the view the fitted mouth mask may still cut (their lips within the
// fade the view's border leaves; --from-lips holds them all)
constexpr size_t kGridCutInView = 10;
constexpr double kCircleCurveMm = 0.1;  // a smooth curve through 8 points of a 10-mm circle stays this close to it

/// A private copy of the talent fixture's model.
fs::path modelCopy(const test::TempDir& tmp) {
  const fs::path m = tmp.path() / "m";
  test::copyFolder(test::talentAppFixture() / "m", m);
  return m;
}

/// Contours scaled about their centroid.
PartContours scaled(const PartContours& c, double s) {
  PartContours out = c;
  for (auto* poly : {&out.inner, &out.outer}) {
    glm::dvec2 centre(0.0);
    for (const auto& p : c.inner) centre += p;
    centre /= static_cast<double>(c.inner.size());
    for (auto& p : *poly) p = centre + s * (p - centre);
  }
  return out;
}

const ModelPart& mouthPart(const ModelDatabase& db) {
  for (const auto& p : db.parts())
    if (p.name == "mouth") return p;
  throw DataError("the model has no mouth");
}

/// The mouth mask's coverage now, and fitted (grown from it).
struct FitCoverage {
  MaskCoverage now, fitted;
  PartContours contours;
  double seamNow = NAN, seamFitted = NAN;  // meanMaskSeam, grey levels a pixel
};
FitCoverage fitAndCount(const fs::path& model, const std::string& part = "mouth") {
  const ModelDatabase db = ModelDatabase::open(model);
  const ModelPart& p = maskablePart(db, part);
  const HeadModel head = buildGenericHead();
  const PartFeatures features(p.view, &head);
  const std::vector<ModelFrame> frames = db.frames();
  FitCoverage r;
  r.now = maskCoverage(frames, db.maskAlpha(part), features);
  const auto current = db.mask(part);
  r.contours = fitMaskToSamples(frames, features, {}, current ? &current->contours : nullptr);
  r.fitted = maskCoverage(frames, partAlpha(r.contours, p.view), features);
  const TalkingHead th = TalkingHead::open(model, head);
  r.seamNow = meanMaskSeam(th, part, alphaMask8(db.maskAlpha(part)));
  r.seamFitted = meanMaskSeam(th, part, alphaMask8(partAlpha(r.contours, p.view)));
  std::printf("%s seam: now %.2f, fitted %.2f grey levels a pixel\n", part.c_str(), r.seamNow, r.seamFitted);
  return r;
}

size_t filesIn(const fs::path& dir) {
  size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

}  // namespace

TEST(MaskEdit, ContoursAreCheckedWithTheReason) {
  PartContours ok{{{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}, {{-2, -2}, {2, -2}, {2, 2}, {-2, 2}}};
  EXPECT_FALSE(contourProblem(ok).has_value());
  PartContours two = ok;
  two.inner.resize(2);
  EXPECT_NE(contourProblem(two).value_or("").find("at least 3 points"), std::string::npos);
  PartContours bowtie = ok;
  bowtie.inner = {{-1, -1}, {1, 1}, {1, -1}, {-1, 1}};
  EXPECT_NE(contourProblem(bowtie).value_or("").find("inner contour crosses itself"), std::string::npos);
  PartContours leaves = ok;
  leaves.inner[1] = {3, -1};
  EXPECT_NE(contourProblem(leaves).value_or("").find("crosses the outer"), std::string::npos);
  PartContours outside = ok;
  outside.inner = {{5, 5}, {6, 5}, {6, 6}};
  EXPECT_NE(contourProblem(outside).value_or("").find("leaves the outer"), std::string::npos);
}

TEST(MaskEdit, ASavedMaskIsDrawnWhereItChangedAndUndoBringsTheOldOneBack) {
  test::TempDir tmp;
  const fs::path m = modelCopy(tmp);
  const HeadModel head = buildGenericHead();
  const TalkingHead before = TalkingHead::open(m, head);
  ModelDatabase db = ModelDatabase::open(m);
  const auto old = db.mask("mouth");
  ASSERT_TRUE(old && !old->painted);
  const size_t files = filesIn(m / "masks");
  const EditResult r = db.setMask("mouth", scaled(old->contours, 0.8), "a tighter mouth mask");
  EXPECT_GT(r.historyId, 0);
  const auto now = db.mask("mouth");
  ASSERT_TRUE(now);
  EXPECT_NE(now->png, old->png);
  EXPECT_TRUE(fs::exists(old->png)) << "the old mask stays for the history";
  EXPECT_EQ(filesIn(m / "masks"), files + 1);
  // Rendered with the new mask: different where the two masks differ in the frame, nowhere else.
  const TalkingHead after = TalkingHead::open(m, head);
  const auto& frames = before.frames();
  PlayerFrame f;
  f.base = frames.front().id, f.mouth = frames[frames.size() / 2].id;  // another frame's mouth over a base
  const cv::Mat r0 = makeHeadRenderer(before, HeadRendererKind::TwoAndHalfD)->render(f);
  const cv::Mat r1 = makeHeadRenderer(after, HeadRendererKind::TwoAndHalfD)->render(f);
  const PartOverlay& o0 = *before.overlay("mouth");
  const PartOverlay& o1 = *after.overlay("mouth");
  const cv::Mat white(o0.view().height, o0.view().width, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::Mat a0(r0.size(), CV_8UC3, cv::Scalar(0, 0, 0)), a1 = a0.clone();
  const Pose pose = before.frame(f.base).pose;
  o0.draw(a0, white, pose, before.camera(), {false});
  o1.draw(a1, white, pose, after.camera(), {false});
  // Where the alpha changed, and where either mask draws at all (the sample's colour is matched
  // over its soft border, so a new border may shade the whole sample; the base frame stays).
  cv::Mat alphaDiff, renderDiff, grey, g0, g1;
  cv::absdiff(a0, a1, alphaDiff);
  cv::cvtColor(alphaDiff, grey, cv::COLOR_BGR2GRAY);
  const cv::Mat alphaChanged = grey > 0;
  cv::cvtColor(a0, g0, cv::COLOR_BGR2GRAY);
  cv::cvtColor(a1, g1, cv::COLOR_BGR2GRAY);
  cv::Mat drawn = (g0 > 0) | (g1 > 0);
  cv::dilate(drawn, drawn, cv::Mat(), {-1, -1}, kWarpReachPx);
  cv::absdiff(r0, r1, renderDiff);
  cv::cvtColor(renderDiff, grey, cv::COLOR_BGR2GRAY);
  const cv::Mat moved = grey > kUnchangedGrey;
  const int changed = cv::countNonZero(moved), whereAlpha = cv::countNonZero(moved & alphaChanged);
  const int elsewhere = cv::countNonZero(moved & ~drawn);
  std::printf(
      "the tighter mask: %d pixels of the render changed, %d of them where the alpha changed, %d outside "
      "both masks\n",
      changed, whereAlpha, elsewhere);
  EXPECT_GT(whereAlpha, 50);
  EXPECT_GT(whereAlpha, changed * 9 / 10);
  EXPECT_EQ(elsewhere, 0);
  // Undo: the old mask again (its image); redo: the new one.
  ASSERT_TRUE(db.undo().has_value());
  EXPECT_EQ(db.mask("mouth")->png, old->png);
  EXPECT_EQ(db.mask("mouth")->contours.inner, old->contours.inner);
  ASSERT_TRUE(db.redo().has_value());
  EXPECT_EQ(db.mask("mouth")->png, now->png);
}

TEST(MaskEdit, BadMasksAreRefusedAndNothingChanges) {
  test::TempDir tmp;
  const fs::path m = modelCopy(tmp);
  ModelDatabase db = ModelDatabase::open(m);
  const auto old = db.mask("mouth");
  const size_t files = filesIn(m / "masks"), history = db.history().size();
  PartContours two = old->contours;
  two.outer.resize(2);
  EXPECT_THROW(db.setMask("mouth", two), DataError);
  try {
    db.importMask("mouth", cv::Mat(10, 12, CV_8U, cv::Scalar(255)), "krita");
    ADD_FAILURE() << "a painted mask of the wrong size was taken";
  } catch (const DataError& e) {
    std::printf("%s\n", e.what());
    EXPECT_NE(std::string(e.what()).find("12x10"), std::string::npos);
  }
  EXPECT_THROW(db.setMask("nose", old->contours), DataError);
  EXPECT_EQ(filesIn(m / "masks"), files);
  EXPECT_EQ(db.history().size(), history);
  EXPECT_EQ(db.mask("mouth")->png, old->png);
}

TEST(MaskEdit, APaintedMaskIsTheAlphaAsPainted) {
  test::TempDir tmp;
  const fs::path m = modelCopy(tmp);
  ModelDatabase db = ModelDatabase::open(m);
  const ModelPart* mouth = &mouthPart(db);
  cv::Mat painted(mouth->view.height, mouth->view.width, CV_16U, cv::Scalar(0));
  cv::circle(painted, {painted.cols / 2, painted.rows / 2}, painted.rows / 3, cv::Scalar(65535), cv::FILLED);
  db.importMask("mouth", painted, "gimp");
  const auto mk = db.mask("mouth");
  ASSERT_TRUE(mk);
  EXPECT_TRUE(mk->painted);
  const cv::Mat a = db.maskAlpha("mouth");
  EXPECT_FLOAT_EQ(a.at<float>(painted.rows / 2, painted.cols / 2), 1.0f);
  EXPECT_FLOAT_EQ(a.at<float>(0, 0), 0.0f);
  EXPECT_NO_THROW(TalkingHead::open(m, buildGenericHead())) << "synthesis opens it";
}

TEST(MaskEdit, TheFittedMaskHoldsEverySamplesLips) {
  const FitCoverage c = fitAndCount(test::talentAppFixture() / "m");
  EXPECT_FALSE(contourProblem(c.contours).has_value());
  std::printf("now %s; fitted %s\n", c.now.summary("mouth").c_str(), c.fitted.summary("mouth").c_str());
  EXPECT_GT(c.fitted.checked, 0);
  EXPECT_EQ(c.fitted.cutFrames.size(), static_cast<size_t>(c.fitted.outsideView));
  EXPECT_LE(c.fitted.cutFrames.size(), c.now.cutFrames.size());
  EXPECT_TRUE(c.contours.smooth) << "a few points on smooth curves";
  EXPECT_LE(c.seamFitted, c.seamNow + kSeamSlack) << "the fit keeps the mask's fade where it need not move";
  EXPECT_LE(c.contours.inner.size(), 24u) << "points a technician can edit";
}

TEST(MaskEdit, AnEyesMaskIsCheckedAndFittedAgainstItsLids) {
  const ModelDatabase db = ModelDatabase::open(test::talentAppFixture() / "m");
  const FitCoverage c = fitAndCount(test::talentAppFixture() / "m", "eye-left");
  EXPECT_LE(c.seamFitted, c.seamNow + kSeamSlack);
  std::printf("eye-left: now %s; fitted %s (%zu points)\n", c.now.summary("eye-left").c_str(),
              c.fitted.summary("eye-left").c_str(), c.contours.inner.size());
  EXPECT_EQ(c.now.feature, "lids");
  EXPECT_GT(c.now.checked, 0);
  EXPECT_NE(c.now.summary("eye-left").find("lids"), std::string::npos);
  EXPECT_EQ(c.fitted.cutFrames.size(), static_cast<size_t>(c.fitted.outsideView));
  // The lids: the corners of the head model, the lid gap about the globe's centre.
  const HeadModel head = buildGenericHead();
  const PartFeatures lids(maskablePart(db, "eye-left").view, &head);
  ModelFrame f;
  f.eyeHeightMm = 8;
  const auto pts = lids.points(f);
  ASSERT_EQ(pts.size(), 4u);
  EXPECT_NEAR(pts[0].y - pts[1].y, 8.0, 1e-9);
  f.eyeHeightMm = NAN;
  EXPECT_TRUE(lids.points(f).empty()) << "an eye not measured has no lid points";
  EXPECT_THROW(PartFeatures(maskablePart(db, "eye-left").view), DataError) << "an eye needs the head's corners";
}

TEST(MaskEdit, SmoothContoursPassThroughTheirPointsAndRoundTheMask) {
  // Eight points on a circle of 10 mm: the smooth curve stays on it, the polygon cuts its chords.
  std::vector<glm::dvec2> circle, wide;
  for (int k = 0; k < 8; ++k) {
    const double a = 2 * std::numbers::pi * k / 8;
    circle.push_back(10.0 * glm::dvec2(std::cos(a), std::sin(a)));
    wide.push_back(16.0 * glm::dvec2(std::cos(a), std::sin(a)));
  }
  const std::vector<glm::dvec2> curve = closedSmoothCurve(circle, PartContours::kCurveSteps);
  ASSERT_EQ(curve.size(), circle.size() * PartContours::kCurveSteps);
  double worst = 0;
  for (size_t i = 0; i < curve.size(); ++i) {
    worst = std::max(worst, std::abs(glm::length(curve[i]) - 10.0));
    if (i % PartContours::kCurveSteps == 0) EXPECT_NEAR(glm::length(curve[i] - circle[i / 8]), 0.0, 1e-9);
  }
  std::printf("the smooth curve through 8 points of a 10-mm circle: %.3f mm off it at worst\n", worst);
  EXPECT_LT(worst, kCircleCurveMm);
  PartContours polygon{circle, wide}, smooth{circle, wide, true};
  EXPECT_FALSE(contourProblem(smooth).has_value());
  const PartView view{"mouth", 400, 400, 10.0, {-20, 20}, {0, 0}};  // 0.1-mm pixels
  // Between two points (22.5 degrees), 9.6 mm out: outside the polygon's chord (9.24), inside the curve.
  const glm::dvec2 px = view.toPixel(9.6 * glm::dvec2(std::cos(std::numbers::pi / 8), std::sin(std::numbers::pi / 8)));
  const int x = static_cast<int>(px.x), y = static_cast<int>(px.y);
  EXPECT_LT(alphaMask(polygon, view).at<float>(y, x), 1.0f);
  EXPECT_FLOAT_EQ(alphaMask(smooth, view).at<float>(y, x), 1.0f);
}

TEST(MaskEdit, SmoothContoursAreSavedAndReadAsSmooth) {
  test::TempDir tmp;
  const fs::path m = modelCopy(tmp);
  ModelDatabase db = ModelDatabase::open(m);
  PartContours c = db.mask("mouth")->contours;
  ASSERT_FALSE(c.smooth);
  c.smooth = true;
  db.setMask("mouth", c, "smooth curves");
  EXPECT_TRUE(ModelDatabase::open(m).mask("mouth")->contours.smooth);
  EXPECT_TRUE(db.undo().has_value());
  EXPECT_FALSE(db.mask("mouth")->contours.smooth) << "the database's undo: the polygons again";
  // masks.json: version 2 with a smooth part, version 1 (readable by older readers) without.
  MaskContours file;
  file.parts["mouth"] = c;
  writeMaskContours(file, tmp.path() / "smooth.json");
  EXPECT_TRUE(readMaskContours(tmp.path() / "smooth.json").find("mouth")->smooth);
  EXPECT_NE(test::readBytes(tmp.path() / "smooth.json").find("\"version\": 2"), std::string::npos);
  file.parts["mouth"].smooth = false;
  writeMaskContours(file, tmp.path() / "polygon.json");
  EXPECT_NE(test::readBytes(tmp.path() / "polygon.json").find("\"version\": 1"), std::string::npos);
  std::string bad = test::readBytes(tmp.path() / "smooth.json");
  bad.replace(bad.find("\"smooth\""), 8, "\"wavy\"");
  test::writeBytes(tmp.path() / "bad.json", bad);
  try {
    readMaskContours(tmp.path() / "bad.json");
    ADD_FAILURE() << "a curve of an unknown kind was taken";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("wavy"), std::string::npos) << e.what();
  }
}

TEST(MaskEdit, OnGridS1TheFittedMaskCutsFewerLipsThanTheBuilds) {
  const fs::path fx = test::gridAppFixture();
  if (fx.empty()) GTEST_SKIP() << "real data ../shared/data/grid/s1 is absent";
  const FitCoverage c = fitAndCount(fx / "m");
  std::printf("GRID s1: now %s; fitted %s\n", c.now.summary("mouth").c_str(), c.fitted.summary("mouth").c_str());
  EXPECT_LT(c.fitted.cutFrames.size(), c.now.cutFrames.size());
  EXPECT_EQ(c.fitted.outsideView, c.now.outsideView);
  EXPECT_LE(c.fitted.cutFrames.size(), static_cast<size_t>(c.fitted.outsideView) + kGridCutInView);
  EXPECT_LE(c.seamFitted, c.seamNow + kSeamSlack);
}

TEST(MaskEdit, TheEditorsEditsMirrorAndKeepTheRest) {
  const PartContours c{{{-2, -1}, {0, -2}, {2, -1}, {2, 1}, {-2, 1}}, {{-4, -3}, {4, -3}, {4, 3}, {-4, 3}}};
  // A point moved with the mirror: its partner across x = 0 moves the mirrored way.
  const PartContours m = movedPoint(c, MaskContour::Inner, 2, {2.5, -1.5}, 0.0);
  EXPECT_EQ(m.inner[2], glm::dvec2(2.5, -1.5));
  EXPECT_EQ(m.inner[0], glm::dvec2(-2.5, -1.5));
  EXPECT_EQ(m.inner[1], c.inner[1]);
  EXPECT_EQ(m.outer, c.outer);
  // On the axis: no partner.
  const PartContours axis = movedPoint(c, MaskContour::Inner, 1, {0, -2.5}, 0.0);
  EXPECT_EQ(axis.inner[1], glm::dvec2(0, -2.5));
  EXPECT_EQ(axis.inner[0], c.inner[0]);
  EXPECT_EQ(insertedPoint(c, MaskContour::Outer, 1, {4.2, 0}).outer.size(), 5u);
  EXPECT_EQ(insertedPoint(c, MaskContour::Outer, 1, {4.2, 0}).outer[2], glm::dvec2(4.2, 0));
  EXPECT_EQ(removedPoint(c, MaskContour::Inner, 1).inner.size(), 4u);
  EXPECT_EQ(movedContour(c, MaskContour::Outer, {1, 0}).outer[0], glm::dvec2(-3, -3));
  const PartContours s = scaledContour(c, MaskContour::Outer, 0.5);
  EXPECT_EQ(s.outer[2], glm::dvec2(2, 1.5));
  EXPECT_TRUE(contourProblem(scaledContour(c, MaskContour::Outer, 0.3)).has_value()) << "the outer inside the inner";
}

TEST(MaskEdit, TheSeamIsTheGradientAcrossTheSoftBorder) {
  const TalkingHead& th = TalkingHead::open(test::talentAppFixture() / "m", buildGenericHead());
  const int64_t base = th.frames().front().id;
  const cv::Mat flat = renderBaseFrame(th, base);
  ASSERT_EQ(flat.cols, th.camera().width);
  const Pose& pose = th.frame(base).pose;
  const double own = seamGradient(flat, *th.overlay("mouth"), pose, th.camera());
  // The base frame with a mouth sample of a darker copy drawn hard-edged: a seam.
  cv::Mat hard = flat.clone();
  const PartOverlay& o = *th.overlay("mouth");
  const cv::Mat binary = o.alpha() > 127;  // its edge in the middle of the soft border
  const PartOverlay square(o.normalizer(), binary);
  const cv::Mat dark(o.view().height, o.view().width, CV_8UC3, cv::Scalar(20, 20, 20));
  OverlayBlend plain;
  plain.matchColour = false;
  square.draw(hard, dark, pose, th.camera(), plain);
  const double cut = seamGradient(hard, o, pose, th.camera());
  std::printf("seam of the base frame itself %.2f, with a dark patch pasted hard-edged %.2f grey levels a pixel\n", own,
              cut);
  EXPECT_TRUE(std::isfinite(own));
  EXPECT_GT(cut, own);
}

TEST(MaskEdit, AMaskSetForAPreviewIsDrawnAndTheModelStaysAsItWas) {
  const fs::path m = test::talentAppFixture() / "m";
  TalkingHead th = TalkingHead::open(m, buildGenericHead());
  const auto renderer = makeHeadRenderer(th, HeadRendererKind::TwoAndHalfD);
  PlayerFrame f;
  f.base = th.frames().front().id, f.mouth = th.frames()[th.frames().size() / 2].id;
  const cv::Mat before = renderer->render(f);
  const ModelPart* mouth = &mouthPart(th.database());
  const PartContours tight = scaled(th.database().mask("mouth")->contours, 0.7);
  th.setMaskAlpha("mouth", alphaMask8(partAlpha(tight, mouth->view)));
  const cv::Mat after = renderer->render(f);
  cv::Mat d;
  cv::absdiff(before, after, d);
  cv::cvtColor(d, d, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(d > kUnchangedGrey), 50) << "the renderer made before draws through the new mask";
  EXPECT_THROW(th.setMaskAlpha("mouth", cv::Mat(4, 4, CV_8U, cv::Scalar(255))), DataError);
  EXPECT_THROW(th.setMaskAlpha("nose", cv::Mat(4, 4, CV_8U, cv::Scalar(255))), DataError);
  EXPECT_EQ(TalkingHead::open(m, buildGenericHead()).overlay("mouth")->alpha().at<uint8_t>(0, 0),
            ModelDatabase::open(m).maskAlpha("mouth").at<float>(0, 0) * 255)
      << "the model on disk as it was";
}
