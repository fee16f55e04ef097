// The skin's grain (issue 25, goal 6): the renderer's noise, where it goes on a sample, the
// calibration that sets it from the recordings, and the model's grain file.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "../apps/AppFixtures.h"
#include "TestSupport.h"
#include "thead/analysis/SessionAnalysis.h"
#include "thead/base/Error.h"
#include "thead/base/Progress.h"
#include "thead/model/GenericHead.h"
#include "thead/pipeline/FinalVideoCheck.h"
#include "thead/player/Grain.h"
#include "thead/player/LowerFace.h"
#include "thead/player/PartOverlay.h"
#include "thead/player/TalkingHead.h"
#include "thead/session/Session.h"

using namespace thead;
using namespace thead::core;
namespace fs = std::filesystem;

namespace {

constexpr double kSdShare = 0.05;        // the noise's sd against the one asked for, relative
constexpr double kLipGrainShare = 0.25;  // detail the grain adds on the lips, against on the skin
// The grained video's detail inside the mask over the recording's, at least / at most. The mouth
// is drawn sharpened (TalkingHead::sharpen), which gives back some of the detail as edges, so less
// grain is calibrated: 0.89 on these 4 sentences, 0.92 on 20 (1.00 on 20 before the sharpening).
constexpr double kGridDetailLow = 0.85;
constexpr double kGridDetailHigh = 1.12;
constexpr int kGridClosedMissesMore = 2;  // closed frames the grain may cost on 4 GRID sentences
// The grained base face's detail over the recording's, at least (0.89 on these 4 and on 20
// sentences with the crop twice the head's width; 0.85 on 20 when its grain was calibrated on the
// whole crop, backdrop and hair, instead of the face).
constexpr double kGridBaseDetailLow = 0.85;
// The lips' sharpness on the video over the recording's, at least: the mouth drawn sharpened
// (0.97 on 20 sentences; 0.89 before the sharpening).
constexpr double kGridLipSharpnessLow = 0.92;
// The recorded texture a re-rendered mouth keeps (PartGrain::textureCorrelation), at least: 0.79
// with bicubic samples, 0.75 with bilinear ones (the same 72 frames).
constexpr double kGridMouthTextureKept = 0.77;
// A mouth re-rendered on its own recorded frame: its colour (B - G, R - G) off the recording's by
// at most this, grey levels (-0.1 / +0.0 on 200 frames): the samples' storage and colour match add
// no cast of their own.
constexpr double kGridMouthColourLevels = 1.0;

/// A plain sample of the mouth's view: skin, a red lip band across the middle with a dark line.
cv::Mat skinAndLips(const PartView& v, cv::Rect* lips) {
  cv::Mat s(v.height, v.width, CV_8UC3, cv::Scalar(120, 150, 190));
  *lips = cv::Rect(v.width / 4, v.height / 2 - 6, v.width / 2, 12);
  s(*lips).setTo(cv::Scalar(95, 90, 175));
  s(cv::Rect(lips->x, lips->y + 5, lips->width, 2)).setTo(cv::Scalar(50, 45, 90));
  return s;
}

}  // namespace

TEST(Grain, TheNoiseHasItsSdAndIsTheSameForTheSameSeed) {
  const cv::Mat a = grainNoise({200, 160}, 3.0, 7), b = grainNoise({200, 160}, 3.0, 7),
                c = grainNoise({200, 160}, 3.0, 8);
  cv::Scalar mean, sd;
  cv::meanStdDev(a, mean, sd);
  EXPECT_NEAR(sd[0], 3.0, 3.0 * kSdShare);
  EXPECT_NEAR(mean[0], 0.0, 0.1);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_INF), 1.0);
}

TEST(Grain, GoesOnTheSkinAndNotOnTheLips) {
  const HeadModel head = buildGenericHead();
  const PartNormalizer n(head, parts::kMouth, 1.0, {0, 0});
  const PartOverlay o(n, cv::Mat());
  const CameraIntrinsics cam = CameraIntrinsics::talentDefault(360, 288);
  Pose pose;
  pose.translationMm = {0, 0, 600};
  cv::Rect lips;
  const cv::Mat sample = skinAndLips(o.view(), &lips);
  // The soft border the grain's skin level is read from: a mask with an opaque middle and a soft rim.
  cv::Mat alpha(o.view().height, o.view().width, CV_8U, cv::Scalar(128));
  alpha(cv::Rect(6, 6, alpha.cols - 12, alpha.rows - 12)).setTo(255);
  const PartOverlay soft(n, alpha);
  const cv::Mat base(288, 360, CV_8UC3, cv::Scalar(120, 150, 190));
  cv::Mat plain = base.clone(), grained = base.clone(), again = base.clone();
  OverlayBlend b;
  soft.draw(plain, sample, pose, cam, b);
  b.grainSd = 4, b.grainSeed = 3;
  soft.draw(grained, sample, pose, cam, b);
  soft.draw(again, sample, pose, cam, b);
  EXPECT_EQ(cv::norm(grained, again, cv::NORM_INF), 0.0) << "the same seed, the same picture";
  // Where the lips and the skin land in the frame: the sample's pixels drawn white on black.
  cv::Mat lipSample(sample.size(), CV_8UC3, cv::Scalar::all(0)), skinSample(sample.size(), CV_8UC3, cv::Scalar::all(0));
  lipSample(lips).setTo(cv::Scalar::all(255));
  skinSample(cv::Rect(8, 8, sample.cols - 16, lips.y - 12)).setTo(cv::Scalar::all(255));
  auto where = [&](const cv::Mat& s) {
    cv::Mat img(288, 360, CV_8UC3, cv::Scalar::all(0)), g, m;
    o.draw(img, s, pose, cam, {false});
    cv::cvtColor(img, g, cv::COLOR_BGR2GRAY);
    cv::erode(g >= 250, m, cv::Mat(), {-1, -1}, 2);
    return m;
  };
  const cv::Mat onLips = where(lipSample), onSkin = where(skinSample);
  ASSERT_GT(cv::countNonZero(onLips), 50);
  ASSERT_GT(cv::countNonZero(onSkin), 200);
  const double skinAdded = pixelDetail(grained, onSkin) - pixelDetail(plain, onSkin);
  const double lipAdded = pixelDetail(grained, onLips) - pixelDetail(plain, onLips);
  std::printf("detail added: skin %.2f, lips %.2f grey levels\n", skinAdded, lipAdded);
  EXPECT_GT(skinAdded, 1.0);
  EXPECT_LT(lipAdded, kLipGrainShare * skinAdded);
}

TEST(Grain, TheGrainFileIsReadBackAndABadOneIsToldWithItsName) {
  test::TempDir dir;
  EXPECT_TRUE(readGrain(dir.path()).empty()) << "no file: no grain";
  GrainReport r;
  r.parts.push_back({"mouth", 10, 2.0, 1.5, 2.5});
  writeGrain(dir.path(), r);
  const auto g = readGrain(dir.path());
  ASSERT_EQ(g.count("mouth"), 1u);
  EXPECT_DOUBLE_EQ(g.at("mouth"), 2.5);
  for (const char* text : {"{ not json", R"({"format": "thead-grain", "parts": {"mouth": {"sd": -1}}})",
                           R"({"format": "something else", "parts": {}})", R"({"format": "thead-grain"})"}) {
    std::ofstream(grainFile(dir.path())) << text;
    try {
      readGrain(dir.path());
      ADD_FAILURE() << "accepted: " << text;
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find("grain.json"), std::string::npos) << e.what();
    }
  }
  GrainOptions bad;
  bad.parts.clear();
  EXPECT_FALSE(bad.isValid());
}

TEST(Grain, OnGridS1TheGrainGivesTheVideoTheRecordingsDetail) {
  const fs::path fx = test::gridAppFixture();
  if (fx.empty()) GTEST_SKIP() << "GRID s1 is not in ../shared/data (tests/README.md)";
  test::TempDir dir;
  const fs::path model = dir.path() / "m";
  test::copyFolder(fx / "m", model);
  const Session s = Session::open(fx / "s");
  const HeadModel head = buildGenericHead();
  const CameraIntrinsics camera = CameraIntrinsics::talentDefault(360, 288);
  NullProgress np;
  const FaceModel faceModel = test::gridFixtureFaceModel(s, head, camera);
  FinalVideoOptions o;
  for (const char* id : {"bbaf2n", "lbaq6p", "prap5s", "srabzn"}) o.sentences.push_back(id);
  const FinalVideoReport before = checkFinalVideo(TalkingHead::open(model, head), s, faceModel, camera, o, np);
  const GrainReport g = calibrateGrain(TalkingHead::open(model, head), s, GrainOptions{}, np);
  std::printf("%s\n", g.summary().c_str());
  ASSERT_EQ(g.parts.size(), 2u) << "the mouth and the base face";
  EXPECT_TRUE(g.problems.empty());
  for (const PartGrain& p : g.parts)
    EXPECT_LT(p.renderedDetail, p.recordedDetail)
        << p.part << ": a drawn sample, a stored crop, smoother than the recording";
  writeGrain(model, g);
  const TalkingHead th = TalkingHead::open(model, head);
  for (const PartGrain& p : g.parts) EXPECT_DOUBLE_EQ(th.grainSd(p.part), p.sd) << p.part;
  for (const PartGrain& p : g.parts)
    if (p.part == "mouth") {
      EXPECT_GE(p.textureCorrelation, kGridMouthTextureKept);
      EXPECT_LE(std::abs(p.blueShift), kGridMouthColourLevels);
      EXPECT_LE(std::abs(p.redShift), kGridMouthColourLevels);
    }
  const FinalVideoReport after = checkFinalVideo(th, s, faceModel, camera, o, np);
  std::printf("before: %s\n%s\nafter: %s\n%s\n", before.summary().c_str(), before.lowerFaceSummary().c_str(),
              after.summary().c_str(), after.lowerFaceSummary().c_str());
  EXPECT_GE(after.lowerFace.insideDetailOfRecording, kGridDetailLow);
  EXPECT_LE(after.lowerFace.insideDetailOfRecording, kGridDetailHigh);
  EXPECT_GT(after.lowerFace.insideDetailOfRecording, before.lowerFace.insideDetailOfRecording);
  // The base face around the mask: its grain brings it nearer the recording's detail too.
  EXPECT_GT(after.lowerFace.outsideDetailOfRecording, before.lowerFace.outsideDetailOfRecording);
  EXPECT_GE(after.lowerFace.outsideDetailOfRecording, kGridBaseDetailLow);
  EXPECT_GE(after.lowerFace.lipSharpnessOfRecording, kGridLipSharpnessLow);
  EXPECT_GE(after.closedMeasured, before.closedMeasured - kGridClosedMissesMore) << "the lips stay as they were";
}
