// The 3D renderer in the recorded scene (issue 28): the head laid on a recorded frame whose hair
// and neck move with it, the outline soft, the shoulders and backdrop still.
#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../apps/AppFixtures.h"
#include "PlayerFixture.h"
#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/labels/LabelFormat.h"
#include "thead/media/VideoReader.h"
#include "thead/pipeline/FinalVideoCheck.h"
#include "thead/player/RecordedScene.h"
#include "thead/player/Synthesize.h"
#include "thead/player/TalkingHead.h"
#include "thead/session/Session.h"

using namespace thead;
using namespace thead::core;
using test::fixture;

namespace {

// Tolerances.
constexpr double kSeamExcess = 1.5;   // mean gradient over the outline's feather, output over the scene's there
constexpr double kSeamSlack = 2;      // ... plus this, grey levels a pixel
constexpr double kStillLevels = 1.0;  // mean |difference| of the shoulders and the far backdrop under a nod
constexpr double kFollowPx = 1.0;     // the hair's shift under a nod against the forehead's projected shift
// GRID s1, 4 sentences in the 3D renderer (20: 0.922 against the chosen samples' opening, 2.5D
// 0.921): the MP4's analysed opening against the chosen samples', at least.
constexpr double kGridChosenCorrelation = 0.85;

/// A picture without its grain: Gaussian, 2 px.
cv::Mat smooth(const cv::Mat& bgr) {
  cv::Mat out;
  cv::GaussianBlur(bgr, out, cv::Size(), 2.0);
  return out;
}

double meanGradient(const cv::Mat& bgr, const cv::Mat& where) {
  cv::Mat g, gx, gy, mag;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  cv::Sobel(g, gx, CV_32F, 1, 0, 3, 0.125);
  cv::Sobel(g, gy, CV_32F, 0, 1, 3, 0.125);
  cv::magnitude(gx, gy, mag);
  return cv::mean(mag, where)[0];
}

/// The shift (px, x right and y down) that best carries a's patch onto b's, searched +-16 px.
cv::Point shiftOf(const cv::Mat& a, const cv::Mat& b, const cv::Rect& patch) {
  cv::Mat ga, gb;
  cv::cvtColor(a, ga, cv::COLOR_BGR2GRAY);
  cv::cvtColor(b, gb, cv::COLOR_BGR2GRAY);
  cv::Point best(0, 0);
  double bestSad = 1e300;
  for (int dy = -16; dy <= 16; ++dy)
    for (int dx = -16; dx <= 16; ++dx) {
      const cv::Rect moved = patch + cv::Point(dx, dy);
      if ((moved & cv::Rect(0, 0, gb.cols, gb.rows)) != moved) continue;
      cv::Mat diff;
      cv::absdiff(ga(patch), gb(moved), diff);
      const double sad = cv::sum(diff)[0];
      if (sad < bestSad) bestSad = sad, best = cv::Point(dx, dy);
    }
  return best;
}

}  // namespace

TEST(RecordedScene, TheThreeDHeadSitsInItsSceneWithASoftOutline) {
  auto& f = fixture();
  const TalkingHead& th = *f.th;
  ASSERT_TRUE(th.hasBaseFace());
  auto r = makeHeadRenderer(th, HeadRendererKind::ThreeD, RendererKind::Cpu);
  EXPECT_NE(r->description().find("recorded scene"), std::string::npos) << r->description();
  PlayerFrame p;
  p.mouth = p.eyes = th.textureFrame();
  const cv::Mat rest = r->render(p);
  const cv::Mat weight = r->lastHeadWeight().clone();
  ASSERT_EQ(weight.size(), rest.size());
  // The outline's feather: where the head is neither all there nor absent.
  const cv::Mat feather = (weight > 0.1f) & (weight < 0.9f);
  ASSERT_GT(cv::countNonZero(feather), 100);
  const RecordedScene scene(renderBaseFrame(th, th.textureFrame()), th.frame(th.textureFrame()).pose, th.head(),
                            th.camera());
  const cv::Mat behind = scene.at(r->lastPose());
  const double g = meanGradient(rest, feather), g0 = meanGradient(behind, feather);
  std::printf("gradient over the 3D head's outline: %.2f grey levels a pixel (the recorded scene there: %.2f)\n", g,
              g0);
  EXPECT_LT(g, kSeamExcess * g0 + kSeamSlack);
  // None of the key colour shows anywhere.
  cv::Mat keyed;
  cv::inRange(rest, cv::Scalar(200, 0, 200), cv::Scalar(255, 60, 255), keyed);
  EXPECT_EQ(cv::countNonZero(keyed), 0);
  // Outside the head the picture is the scene (with the base face's grain: compared blurred).
  const cv::Mat outside = weight == 0.0f;
  cv::Mat d;
  cv::absdiff(smooth(rest), smooth(behind), d);
  EXPECT_LT(cv::mean(d, outside)[0], kStillLevels);

  // A nod: the shoulders and the backdrop beside the head stay.
  p.head.rotationDeg = {6, 0, 0};
  const cv::Mat nod = r->render(p);
  const cv::Rect shoulders(0, nod.rows - 20, nod.cols, 20), side(0, 0, 20, nod.rows / 2);
  cv::absdiff(smooth(rest), smooth(nod), d);
  EXPECT_LT(cv::mean(d(shoulders))[0], kStillLevels);
  EXPECT_LT(cv::mean(d(side))[0], kStillLevels);
  cv::imwrite((f.dir / "scene-3d-rest.png").string(), rest);
  cv::imwrite((f.dir / "scene-3d-nod.png").string(), nod);
}

// The scene's head region follows the head: on a textured scene, the band just above the top of
// the head's outline (the hair) moves as a point there rigid with the skull projects, under a nod
// and under a tilt; where
// the neck meets the shoulders and beside the head, nothing moves.
TEST(RecordedScene, TheHairMovesWithTheHeadAndTheShouldersStay) {
  auto& f = fixture();
  const TalkingHead& th = *f.th;
  const CameraIntrinsics& cam = th.camera();
  cv::Mat scene(cam.height, cam.width, CV_8UC3);
  cv::RNG rng(5);
  cv::Mat noise(cam.height / 4, cam.width / 4, CV_8UC3);
  rng.fill(noise, cv::RNG::UNIFORM, 40, 220);
  cv::resize(noise, scene, scene.size(), 0, 0, cv::INTER_CUBIC);  // texture a few pixels across
  // The recorded head lowered by 40 mm: room above it in the frame for the hair.
  Pose pose = th.frame(th.textureFrame()).pose;
  pose.translationMm.y += 40;
  const RecordedScene s(scene, pose, th.head(), cam);
  const HeadPart& base = *th.head().part(parts::kBase);
  // The top of the outline: the vertex projecting highest.
  auto px = [&](const Pose& q, const glm::dvec3& v) { return cam.project(q.toCamera(v)); };
  size_t top = 0;
  for (size_t i = 0; i < base.vertices.size(); ++i)
    if (px(pose, base.vertices[i]).y < px(pose, base.vertices[top]).y) top = i;
  const glm::dvec2 t0 = px(pose, base.vertices[top]);
  const double eyes = glm::length(px(pose, th.head().landmarkPosition(landmarks::kEyeLeftOuter)) -
                                  px(pose, th.head().landmarkPosition(landmarks::kEyeRightOuter)));
  const cv::Rect hair(static_cast<int>(t0.x - 0.4 * eyes), static_cast<int>(t0.y - 0.35 * eyes),
                      static_cast<int>(0.8 * eyes), static_cast<int>(0.3 * eyes));
  ASSERT_EQ(hair & cv::Rect(0, 14, cam.width, cam.height - 28), hair) << "room above the head";
  const glm::dvec3 pivot = th.head().landmarkPosition(landmarks::kSkullBase);
  // The hair at the patch's centre, rigid with the skull: above the top vertex (head frame y up)
  // by the patch centre's height over it.
  const double mmPerPx = pose.toCamera(base.vertices[top]).z / cam.fx;
  const glm::dvec3 hairPoint = base.vertices[top] + glm::dvec3(0, (t0.y - (hair.y + 0.5 * hair.height)) * mmPerPx, 0);
  for (const glm::dvec3 turn : {glm::dvec3(6, 0, 0), glm::dvec3(0, 0, 2)}) {
    const Pose moved = articulate(pose, HeadMotion{turn, {0, 0, 0}}, pivot);
    const glm::dvec2 t1 = px(moved, hairPoint) - px(pose, hairPoint) + t0;
    const cv::Mat img = s.at(moved);
    const cv::Point d = shiftOf(scene, img, hair);
    std::printf(
        "head turned (%g, %g, %g) degrees: the hair above it moves (%d, %d) px, a point there rigid with the skull "
        "(%.1f, %.1f)\n",
        turn.x, turn.y, turn.z, d.x, d.y, t1.x - t0.x, t1.y - t0.y);
    EXPECT_NEAR(d.x, t1.x - t0.x, kFollowPx + 0.5);  // + the integer search's half pixel
    EXPECT_NEAR(d.y, t1.y - t0.y, kFollowPx + 0.5);
    // Where the motion's weight is 0 (the shoulders, the backdrop aside) nothing moves.
    cv::Mat diff;
    cv::absdiff(scene, img, diff);
    EXPECT_LT(cv::mean(diff, s.motionWeight() == 0.0f)[0], 0.01);
  }
  // The weight is 0 from where the neck meets the shoulders.
  const double neck = px(pose, th.head().landmarkPosition(landmarks::kNeckBase)).y;
  if (neck < cam.height)
    EXPECT_EQ(cv::countNonZero(s.motionWeight().rowRange(static_cast<int>(std::ceil(neck)), cam.height)), 0);
  EXPECT_GT(cv::countNonZero(s.motionWeight() == 0.0f), 0);
  EXPECT_GT(s.motionWeight().at<float>(hair.y, hair.x + hair.width / 2), 0.99f);
}

// Each synthesis's texture frame comes from a recording drawn by its seed, as the 2.5D base frames
// do, never from the sentence left out, and is the frame of that recording nearest the rest pose
// with the lips closed.
TEST(RecordedScene, EachSeedTexturesTheHeadFromAnotherRecording) {
  auto& f = fixture();
  const TalkingHead& th = *f.th;
  const std::string out = th.frame(th.textureFrame()).sentence;  // left out: never drawn
  std::set<std::string> drawn;
  for (uint64_t seed = 1; seed <= 24; ++seed) {
    const int64_t id = chooseTextureFrame(th, seed, out);
    const ModelFrame& mf = th.frame(id);
    EXPECT_NE(mf.sentence, out);
    drawn.insert(mf.sentence);
    // The recording's frame with the least opening among those as near the rest pose: its lips
    // at most as open as the recording's median frame's.
    std::vector<double> openings;
    for (const auto& g : th.frames())
      if (g.sentence == mf.sentence && std::isfinite(g.openingMm)) openings.push_back(g.openingMm);
    std::nth_element(openings.begin(), openings.begin() + openings.size() / 2, openings.end());
    EXPECT_LE(mf.openingMm, openings[openings.size() / 2]) << mf.sentence;
  }
  EXPECT_GE(drawn.size(), 3u) << "seeds draw other recordings";
  EXPECT_EQ(chooseTextureFrame(th, 5, out), chooseTextureFrame(th, 5, out)) << "the same seed, the same frame";
}

TEST(RecordedScene, ABadSceneOrHeadIsAClearError) {
  auto& f = fixture();
  const TalkingHead& th = *f.th;
  const Pose pose = th.frame(th.textureFrame()).pose;
  EXPECT_THROW(RecordedScene(cv::Mat(10, 10, CV_8UC3), pose, th.head(), th.camera()), DataError);
  HeadModel empty;
  const cv::Mat scene(th.camera().height, th.camera().width, CV_8UC3, cv::Scalar::all(90));
  EXPECT_THROW(RecordedScene(scene, pose, empty, th.camera()), DataError);
  // The scene at its own pose is itself.
  const RecordedScene s(scene, pose, th.head(), th.camera());
  cv::Mat d;
  cv::absdiff(s.at(pose), scene, d);
  EXPECT_LT(cv::norm(d, cv::NORM_INF), 1.0);
}

// On GRID s1: the 3D head in its recorded scene is a face the analysis finds and reads as the
// samples the script chose, its outline no sharper than the scene there; the side-by-side
// picture (the recording, the 2.5D renderer, the 3D renderer) goes to build/screenshots.
TEST(RecordedScene, OnGridS1TheThreeDHeadIsReadLikeTheRecording) {
  const std::filesystem::path fx = test::gridAppFixture();
  if (fx.empty()) GTEST_SKIP() << "GRID s1 is not in ../shared/data (tests/README.md)";
  const Session s = Session::open(fx / "s");
  const HeadModel head = buildGenericHead();
  const CameraIntrinsics camera = CameraIntrinsics::talentDefault(360, 288);
  const TalkingHead th = TalkingHead::open(fx / "m", head);
  NullProgress np;
  FinalVideoOptions o;
  o.synthesis.renderer = HeadRendererKind::ThreeD;
  o.synthesis.backend = RendererKind::Cpu;
  o.baseFramesPerSentence = 0;
  for (const char* id : {"bbaf2n", "lbaq6p", "prap5s", "srabzn"}) o.sentences.push_back(id);
  const FinalVideoReport r = checkFinalVideo(th, s, test::gridFixtureFaceModel(s, head, camera), camera, o, np);
  std::printf("3D: %s\n%s\n", r.summary().c_str(), r.lowerFaceSummary().c_str());
  ASSERT_EQ(r.sentences.size(), 4u);
  for (const auto& sen : r.sentences) EXPECT_GE(sen.frames, 70) << sen.id << ": the face found";
  EXPECT_GE(r.chosenCorrelation, kGridChosenCorrelation);

  // One sentence's frames, 3D and 2.5D, its outline measured against the scene behind it.
  const Sentence& one = *s.find("lgwg2n");
  SpeechInput in;
  in.audio = s.resolve(one.video);
  in.labels = readLabels(s.resolve(one.labels));
  SynthesisOptions so;
  so.fps = 25, so.excludeSentence = one.id, so.renderer = HeadRendererKind::ThreeD;
  const AnimationPlan plan = planAnimation(th, in, so);
  auto r3 = makeHeadRenderer(th, HeadRendererKind::ThreeD, RendererKind::Cpu);
  auto r25 = makeHeadRenderer(th, HeadRendererKind::TwoAndHalfD);
  const RecordedScene scene(renderBaseFrame(th, th.textureFrame()), th.frame(th.textureFrame()).pose, th.head(),
                            th.camera());
  auto video = VideoReader::open(s.resolve(one.video));
  SynthesisOptions s25 = so;
  s25.renderer = HeadRendererKind::TwoAndHalfD;
  const AnimationPlan plan25 = planAnimation(th, in, s25);
  double g = 0, g0 = 0;
  std::vector<cv::Mat> tiles;
  for (int i : {20, 45}) {
    ASSERT_LT(i, static_cast<int>(plan.frames.size()));
    const cv::Mat img = r3->render(plan.frames[static_cast<size_t>(i)]);
    const cv::Mat feather = (r3->lastHeadWeight() > 0.1f) & (r3->lastHeadWeight() < 0.9f);
    g += meanGradient(smooth(img), feather), g0 += meanGradient(smooth(scene.at(r3->lastPose())), feather);
    tiles.push_back(video->frame(i));
    tiles.push_back(r25->render(plan25.frames[static_cast<size_t>(i)]));
    tiles.push_back(img);
  }
  std::printf(
      "GRID s1 3D: gradient over the head's outline %.2f grey levels a pixel (the scene there %.2f; both "
      "blurred 2 px)\n",
      g / 2, g0 / 2);
  EXPECT_LT(g, kSeamExcess * g0 + 2 * kSeamSlack);  // summed over the two frames
  cv::Mat rows[2], picture;
  cv::hconcat(std::vector<cv::Mat>(tiles.begin(), tiles.begin() + 3), rows[0]);
  cv::hconcat(std::vector<cv::Mat>(tiles.begin() + 3, tiles.end()), rows[1]);
  cv::vconcat(rows, 2, picture);
  cv::imwrite((test::screenshotDir() / "grid-recording-2.5d-3d.png").string(), picture);
  // Turned, nodded and tilted further than the synthetic motion goes: hair and neck follow.
  std::vector<cv::Mat> turned;
  for (const glm::dvec3 t : {glm::dvec3(0, -8, 0), glm::dvec3(7, 0, 0), glm::dvec3(0, 0, 5)}) {
    PlayerFrame p = plan.frames[20];
    p.head.rotationDeg = t;
    turned.push_back(r3->render(p));
  }
  cv::hconcat(turned, picture);
  cv::imwrite((test::screenshotDir() / "grid-3d-turned-nodded-tilted.png").string(), picture);
}
