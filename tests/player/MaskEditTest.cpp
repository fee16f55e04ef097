// The model's alpha masks edited (thesis §2.3.3, Eq. 2-2): contours checked, saved as an undoable
// database edit, the renderer drawing with the new mask where it changed and nowhere else, a
// painted mask imported, the fit holding every sample's lips. On the apps' virtual-talent fixture.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "../apps/AppFixtures.h"
#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/database/ModelDatabase.h"
#include "thead/database/ModelMasks.h"
#include "thead/model/GenericHead.h"
#include "thead/player/TalkingHead.h"
#include "thead/samples/AlphaMask.h"

using namespace thead;
using namespace thead::core;
namespace fs = std::filesystem;

namespace {

constexpr int kUnchangedGrey = 2;  // grey levels a pixel may move where the mask did not (encoder-free render: 0)
constexpr int kWarpReachPx = 2;    // how far past the alpha's changed pixels the warp and its rounding reach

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
};
FitCoverage fitAndCount(const ModelDatabase& db) {
  const ModelPart& mouth = mouthPart(db);
  const std::vector<ModelFrame> frames = db.frames();
  FitCoverage r;
  r.now = maskCoverage(frames, db.maskAlpha("mouth"), mouth.view);
  r.contours = fitMaskToSamples(frames, mouth.view, {}, &db.mask("mouth")->contours);
  r.fitted = maskCoverage(frames, partAlpha(r.contours, mouth.view), mouth.view);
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
  const FitCoverage c = fitAndCount(ModelDatabase::open(test::talentAppFixture() / "m"));
  EXPECT_FALSE(contourProblem(c.contours).has_value());
  std::printf("now %s; fitted %s\n", c.now.summary("mouth").c_str(), c.fitted.summary("mouth").c_str());
  EXPECT_GT(c.fitted.checked, 0);
  EXPECT_EQ(c.fitted.cutFrames.size(), static_cast<size_t>(c.fitted.outsideView));
  EXPECT_LE(c.fitted.cutFrames.size(), c.now.cutFrames.size());
  const ModelDatabase db = ModelDatabase::open(test::talentAppFixture() / "m");
  for (const auto& p : db.parts())
    if (p.name == "eye-left") EXPECT_THROW(fitMaskToSamples(db.frames(), p.view), DataError) << "no lid points";
}

TEST(MaskEdit, OnGridS1TheFittedMaskCutsFewerLipsThanTheBuilds) {
  const fs::path fx = test::gridAppFixture();
  if (fx.empty()) GTEST_SKIP() << "real data ../shared/data/grid/s1 is absent";
  const FitCoverage c = fitAndCount(ModelDatabase::open(fx / "m"));
  std::printf("GRID s1: now %s; fitted %s\n", c.now.summary("mouth").c_str(), c.fitted.summary("mouth").c_str());
  EXPECT_LT(c.fitted.cutFrames.size(), c.now.cutFrames.size());
  EXPECT_EQ(c.fitted.outsideView, c.now.outsideView);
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
