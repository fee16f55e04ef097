// The lower face (issue 25, goal 6): the chin and the mask's border measured on normalized views,
// the generic mouth part and mask holding a dropped jaw's chin, and on GRID s1 the synthesis's
// chin following the samples it chose.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "../apps/AppFixtures.h"
#include "TestSupport.h"
#include "thead/analysis/SessionAnalysis.h"
#include "thead/base/Progress.h"
#include "thead/model/GenericHead.h"
#include "thead/model/MaskContours.h"
#include "thead/pipeline/FinalVideoCheck.h"
#include "thead/player/LowerFace.h"
#include "thead/player/PartOverlay.h"
#include "thead/player/TalkingHead.h"
#include "thead/samples/AlphaMask.h"
#include "thead/samples/PartNormalizer.h"
#include "thead/session/Session.h"

using namespace thead;
using namespace thead::core;

namespace {

// Tolerances.
constexpr double kChinMm = 0.25;       // the chin step located on a synthetic view
constexpr double kGreyLevels = 1.0;    // a band's mean on a synthetic view
constexpr double kDetailShare = 0.15;  // a band's detail ratio on a synthetic view, relative
// GRID s1, four sentences synthesized with themselves left out. The video's chin against the
// chosen samples', at least: 0.82 on these 4 (0.86 on 20; 0.78-0.83 and 0.89 with bilinear
// samples), each on another recording's base frames, whose own chin line sometimes shows beside
// the sample's (0.93 on 8 when every video played one recording's); 0.22 before the mouth part
// held the chin. The border's step was
// within 2.1 grey levels of the recording's.
constexpr double kGridChinCorrelation = 0.7;
constexpr double kGridChinSpreadShare = 0.6;  // the video's chin moves at least this share of the recording's
constexpr double kGridBorderGreyLevels = 6;   // inside-minus-outside step, video against recording
// The base frames drawn alone against their recordings: the share of the frame outside the crop
// that is wrong (hair and shoulders the backdrop shows). 20 sentences: 2.9% with crops of the
// head's width x 1.1, 1.3% at x 1.5, 0.6% at x 2 (the default).
constexpr double kGridBaseWrongShare = 0.015;

/// The meter over the generic head's mouth part at 1.5 px/mm, with its default mask.
LowerFaceMeter genericMeter() {
  const HeadModel head = buildGenericHead();
  const PartNormalizer n(head, parts::kMouth, 1.5);
  const cv::Mat mask = alphaMask8(alphaMask(*defaultMaskContours(head).find(parts::kMouth), n.view()));
  return LowerFaceMeter(head, mask, n.view());
}

PartView viewOf(int w, int h, double pxPerMm, glm::dvec2 origin) {
  PartView v;
  v.part = parts::kMouth;
  v.width = w, v.height = h, v.pxPerMm = pxPerMm, v.originMm = origin;
  return v;
}

}  // namespace

TEST(LowerFace, TheChinIsTheBrightToDarkStepBelowTheMouth) {
  // 2 px/mm, the mouth centre at (0, -72) 20 px from the top; a lit chin over a dark neck 46 mm
  // below it, the step blurred over a few pixels as a camera would, and a weaker crease above.
  const PartView v = viewOf(80, 180, 2.0, {-20, -62});
  const glm::dvec2 mouth(0, -72);
  const double chinMm = 46.3;
  cv::Mat img(v.height, v.width, CV_8UC3);
  for (int y = 0; y < v.height; ++y) {
    const double below = (y + 0.5 - v.toPixel(mouth).y) / v.pxPerMm;
    double g = below < chinMm ? 180 : 90;
    if (below > 20 && below < 24) g -= 25;  // the crease under the lower lip
    img.row(y).setTo(cv::Scalar(g, g, g));
  }
  cv::GaussianBlur(img, img, cv::Size(1, 9), 0, 1.5);  // down the columns
  const double got = measureChinMm(img, v, mouth);
  EXPECT_NEAR(got, chinMm, kChinMm);
  // No step: no chin. A step past the view's bottom: not located.
  cv::Mat flat(v.height, v.width, CV_8UC3, cv::Scalar(150, 150, 150));
  EXPECT_TRUE(std::isnan(measureChinMm(flat, v, mouth)));
  LowerFaceOptions o;
  o.chinToMm = 30;
  EXPECT_TRUE(std::isnan(measureChinMm(img, v, mouth, o)));
  o.chinToMm = 10;
  EXPECT_FALSE(o.isValid());
}

TEST(LowerFace, TheGenericMouthMaskHoldsADroppedJawsChin) {
  const GenericHeadShape shape;
  const HeadModel head = buildGenericHead(shape);
  const PartNormalizer n(head, parts::kMouth, 2.0);
  const PartView& v = n.view();
  const cv::Mat a = alphaMask(*defaultMaskContours(head).find(parts::kMouth), v);
  auto alphaAt = [&](double belowMm) {
    const glm::dvec2 p = v.toPixel({0, shape.mouthCentre.y - belowMm});
    return a.at<float>(static_cast<int>(p.y), static_cast<int>(p.x));
  };
  // Opaque over the chin and 10 mm below it (a jaw dropped for an open vowel), transparent at the
  // part's edge in the neck; the view holds it all.
  EXPECT_FLOAT_EQ(alphaAt(shape.chinBelowMouth + 10), 1.0f);
  EXPECT_LT(alphaAt(shape.mouthPartDown - 3), 0.05f);
  EXPECT_LE(v.toMm({0.0, static_cast<double>(v.height)}).y, shape.mouthCentre.y - shape.mouthPartDown + 1e-9);
}

TEST(LowerFace, TheBordersBandsReadTheLightAndDetailEitherSide) {
  const LowerFaceMeter meter = genericMeter();
  // Inside the mask grey 150 with a +-10 checker, outside grey 130 with a +-20 checker.
  const cv::Mat& a = meter.alpha();
  cv::Mat img(a.size(), CV_8UC3);
  for (int y = 0; y < a.rows; ++y)
    for (int x = 0; x < a.cols; ++x) {
      const bool in = a.at<float>(y, x) >= 0.5f;
      const double g = (in ? 150 : 130) + ((x + y) % 2 ? 1 : -1) * (in ? 10 : 20);
      img.at<cv::Vec3b>(y, x) = cv::Vec3b::all(static_cast<uint8_t>(g));
    }
  const MaskBorderStats s = meter.border(img);
  EXPECT_NEAR(s.meanStep(), 20, kGreyLevels);
  EXPECT_NEAR(s.detailRatio(), 0.5, 0.5 * kDetailShare);
}

// Blur lowers the lips' sharpness; grain of the renderer's size does not raise it.
TEST(LowerFace, TheLipsSharpnessFallsWithBlurAndNotWithGrain) {
  constexpr double kBlurredAtMost = 0.8;  // a 1-px Gaussian on 1.5 px/mm: sharpness of the sharp
  constexpr double kGrainShare = 0.05;    // 4.7 grey levels of grain move it by at most this share
  const LowerFaceMeter meter = genericMeter();
  // Skin with a dark mouth of sharp edges at the mouth centre (40 x 8 mm).
  cv::Mat sharp(meter.alpha().size(), CV_8UC3, cv::Scalar(120, 140, 190));
  const glm::dvec2 c = meter.view().toPixel(meter.mouthCentreMm());
  const double px = meter.view().pxPerMm;
  cv::rectangle(sharp,
                cv::Rect(cv::Point(static_cast<int>(c.x - 20 * px), static_cast<int>(c.y - 4 * px)),
                         cv::Size(static_cast<int>(40 * px), static_cast<int>(8 * px))),
                cv::Scalar(40, 40, 90), cv::FILLED);
  cv::Mat blurred;
  cv::GaussianBlur(sharp, blurred, cv::Size(), 1.0);
  const double s0 = meter.lipSharpness(sharp);
  ASSERT_TRUE(std::isfinite(s0));
  EXPECT_GT(s0, 0);
  EXPECT_LT(meter.lipSharpness(blurred), kBlurredAtMost * s0);
  EXPECT_NEAR(meter.lipSharpness(withGrain(sharp, 4.7, 3)), s0, kGrainShare * s0);
}

// The skin's sharpness, inside the mask (cheeks and chin) and outside it, falls with blur and
// moves little with grain; the lips do not count in it.
TEST(LowerFace, TheSkinsSharpnessFallsWithBlurAndLeavesOutTheLips) {
  constexpr double kBlurredAtMost = 0.8;  // a 1-px Gaussian on 1.5 px/mm: sharpness of the sharp
  constexpr double kGrainShare = 0.1;     // 2 grey levels of grain move it by at most this share
  const LowerFaceMeter meter = genericMeter();
  // Skin with a darker fold every 8 px, sharp-edged, across the whole view.
  cv::Mat sharp(meter.alpha().size(), CV_8UC3, cv::Scalar(120, 140, 190));
  for (int y = 2; y < sharp.rows; y += 8) sharp.row(y).setTo(cv::Scalar(90, 105, 150));
  cv::Mat blurred;
  cv::GaussianBlur(sharp, blurred, cv::Size(), 1.0);
  const SkinSharpness s0 = meter.skinSharpness(sharp), s1 = meter.skinSharpness(blurred);
  ASSERT_TRUE(std::isfinite(s0.inside) && std::isfinite(s0.outside));
  EXPECT_GT(s0.inside, 0);
  EXPECT_LT(s1.inside, kBlurredAtMost * s0.inside);
  EXPECT_LT(s1.outside, kBlurredAtMost * s0.outside);
  const SkinSharpness g = meter.skinSharpness(withGrain(sharp, 2.0, 3));
  EXPECT_NEAR(g.inside, s0.inside, kGrainShare * s0.inside);
  EXPECT_NEAR(g.outside, s0.outside, kGrainShare * s0.outside);
  // A dark mouth on plain skin: the lips' box is left out, so the skin reads flat.
  cv::Mat mouth(meter.alpha().size(), CV_8UC3, cv::Scalar(120, 140, 190));
  const glm::dvec2 c = meter.view().toPixel(meter.mouthCentreMm());
  const double px = meter.view().pxPerMm;
  cv::rectangle(mouth,
                cv::Rect(cv::Point(static_cast<int>(c.x - 20 * px), static_cast<int>(c.y - 4 * px)),
                         cv::Size(static_cast<int>(40 * px), static_cast<int>(8 * px))),
                cv::Scalar(40, 40, 90), cv::FILLED);
  EXPECT_LT(meter.skinSharpness(mouth).inside, 0.05 * s0.inside);
}

// The three regions' colours: skin inside the mask, the face outside it, and the lips (the
// reddest quarter of the lips' box, not the skin around them or an open mouth's dark).
TEST(LowerFace, TheColoursReadTheLipsTheSkinInsideAndTheFaceOutside) {
  constexpr double kLevels = 0.5;
  const LowerFaceMeter meter = genericMeter();
  const cv::Mat& a = meter.alpha();
  cv::Mat img(a.size(), CV_8UC3);
  for (int y = 0; y < a.rows; ++y)
    for (int x = 0; x < a.cols; ++x)
      img.at<cv::Vec3b>(y, x) = a.at<float>(y, x) >= 0.5f ? cv::Vec3b(110, 140, 190) : cv::Vec3b(100, 130, 170);
  // Lips 30 x 12 mm at the mouth centre (over a quarter of the 52 x 24 mm lips' box: its reddest
  // quarter is lips), a dark gap across them.
  const glm::dvec2 c = meter.view().toPixel(meter.mouthCentreMm());
  const double px = meter.view().pxPerMm;
  const cv::Rect lips(cv::Point(static_cast<int>(c.x - 15 * px), static_cast<int>(c.y - 6 * px)),
                      cv::Size(static_cast<int>(30 * px), static_cast<int>(12 * px)));
  img(lips).setTo(cv::Scalar(90, 80, 170));
  img(cv::Rect(lips.x, lips.y + lips.height / 2 - 1, lips.width, 2)).setTo(cv::Scalar(30, 30, 40));
  const FaceColours f = meter.colours(img);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(f.skinInside[k], cv::Vec3d(110, 140, 190)[k], kLevels) << k;
    EXPECT_NEAR(f.outside[k], cv::Vec3d(100, 130, 170)[k], kLevels) << k;
  }
  // R - G of the lips: near the lips' 90, not the skin's 50.
  EXPECT_GT(f.lips[2] - f.lips[1], 70);
  EXPECT_LT(f.lips[1], 110);
}

// The texture correlation tells a copy from a smoothed copy with as much detail put back as noise.
TEST(LowerFace, TheTextureCorrelationTellsTheSameTextureFromNoise) {
  constexpr double kSame = 0.999, kNoiseAtMost = 0.3;
  cv::Mat texture(64, 64, CV_8UC3);
  cv::randu(texture, cv::Scalar::all(80), cv::Scalar::all(180));
  const cv::Mat mask(texture.size(), CV_8U, cv::Scalar(255));
  cv::Mat smooth;
  cv::GaussianBlur(texture, smooth, cv::Size(), 2.0);
  const cv::Mat regrained = withGrain(smooth, 20, 7);
  EXPECT_GT(detailCorrelation(texture, texture, mask), kSame);
  EXPECT_LT(detailCorrelation(regrained, texture, mask), kNoiseAtMost);
  EXPECT_TRUE(std::isnan(detailCorrelation(texture, texture, cv::Mat::zeros(texture.size(), CV_8U))));
}

TEST(LowerFace, OnGridS1TheSynthesisChinFollowsTheChosenSamples) {
  const std::filesystem::path fx = test::gridAppFixture();
  if (fx.empty()) GTEST_SKIP() << "GRID s1 is not in ../shared/data (tests/README.md)";
  const Session s = Session::open(fx / "s");
  const HeadModel head = buildGenericHead();
  const CameraIntrinsics camera = CameraIntrinsics::talentDefault(360, 288);
  NullProgress np;
  const FaceModel faceModel = test::gridFixtureFaceModel(s, head, camera);
  const TalkingHead th = TalkingHead::open(fx / "m", head);
  FinalVideoOptions o;
  for (const char* id : {"bbaf2n", "lbaq6p", "prap5s", "srabzn"}) o.sentences.push_back(id);
  const FinalVideoReport r = checkFinalVideo(th, s, faceModel, camera, o, np);
  std::printf("%s\n%s\n%s\n", r.summary().c_str(), r.lowerFaceSummary().c_str(), r.baseFrameSummary().c_str());
  ASSERT_EQ(r.sentences.size(), 4u);
  EXPECT_EQ(r.baseFrames.frames, 4 * o.baseFramesPerSentence);
  EXPECT_LT(r.baseFrames.outsideWrongShare, kGridBaseWrongShare);
  EXPECT_GE(r.lowerFace.chinChosenCorrelation, kGridChinCorrelation);
  EXPECT_GE(r.lowerFace.chinSpread, kGridChinSpreadShare * r.lowerFace.recordedChinSpread);
  EXPECT_NEAR(r.lowerFace.meanStep, r.lowerFace.recordedMeanStep, kGridBorderGreyLevels);
}
