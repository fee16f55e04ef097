// The white balance of analyzeVideo (a sentence lit otherwise than the training frames): the skin
// reference of two cheek patches, and the gains that bring a track's skin to the model's.
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "thead/analysis/SessionAnalysis.h"

namespace thead::core {
namespace {

constexpr double kGainTolerance = 1e-9;

// Six pose points of a frontal face: eye corners 40 px apart at y = 100, nostrils below.
std::vector<glm::dvec2> facePoints() {
  return {{220, 100}, {180, 100}, {140, 100}, {100, 100}, {170, 150}, {150, 150}};
}

TEST(WhiteBalance, SkinReferenceReadsTheCheeks) {
  cv::Mat img(240, 320, CV_8UC3, cv::Scalar(10, 20, 30));
  // Cheeks: 0.9 d (d = 40) below the outer corners, 0.15 d inwards -> (214, 136) and (106, 136).
  img(cv::Rect(208, 130, 13, 13)).setTo(cv::Scalar(90, 120, 200));
  img(cv::Rect(100, 130, 13, 13)).setTo(cv::Scalar(90, 120, 200));
  glm::dvec3 ref = skinReference(img, facePoints());
  EXPECT_DOUBLE_EQ(ref.x, 90);
  EXPECT_DOUBLE_EQ(ref.y, 120);
  EXPECT_DOUBLE_EQ(ref.z, 200);
  // Off the frame, or a point missing: unknown.
  auto pts = facePoints();
  for (auto& p : pts) p.y += 200;
  EXPECT_TRUE(std::isnan(skinReference(img, pts).x));
  pts = facePoints();
  pts[4].x = std::nan("");
  EXPECT_TRUE(std::isnan(skinReference(img, pts).x));
}

TEST(WhiteBalance, GainsBringTheTrackSkinToTheModels) {
  FaceModel model;
  model.skinReferenceBgr = {100, 120, 180};
  FaceTrack track;
  for (int k = 0; k < 10; ++k) {
    FaceFrame f;
    f.found = true;
    f.skinBgr = {80, 120, 200};  // a warmer light: less blue, more red
    track.frames.push_back(f);
  }
  glm::dvec3 g = whiteBalanceGains(track, model);
  EXPECT_NEAR(g.x, 100.0 / 80, kGainTolerance);
  EXPECT_NEAR(g.y, 1.0, kGainTolerance);
  EXPECT_NEAR(g.z, 180.0 / 200, kGainTolerance);
  // Measured on frames already balanced by their gains: the gains of the recording.
  for (auto& f : track.frames) f.colourGains = {1.25, 1, 1};
  g = whiteBalanceGains(track, model);
  EXPECT_NEAR(g.x, 100.0 / 64, kGainTolerance);
  // Kept within 0.5..2.
  for (auto& f : track.frames) f.colourGains = {4, 1, 1};
  EXPECT_NEAR(whiteBalanceGains(track, model).x, 2.0, kGainTolerance);
  for (auto& f : track.frames) f.colourGains = glm::dvec3(1.0);
  // Fewer than five frames measured, or no reference: no change.
  track.frames.resize(4);
  EXPECT_EQ(whiteBalanceGains(track, model), glm::dvec3(1.0));
  track.frames.resize(10, track.frames.front());
  model.skinReferenceBgr = glm::dvec3(std::nan(""));
  EXPECT_EQ(whiteBalanceGains(track, model), glm::dvec3(1.0));
}

// Light that changes during a sentence: blocks of frames get their own gains, interpolated
// between block centres; a block measured in fewer than 5 frames takes the sentence's.
TEST(WhiteBalance, BlocksFollowLightThatChangesDuringTheSentence) {
  FaceModel model;
  model.skinReferenceBgr = {100, 120, 180};
  FaceTrack track;
  for (int k = 0; k < 90; ++k) {
    FaceFrame f;
    f.found = true;
    const double blue = 100 - 30.0 * k / 89;  // the blue fades from 100 to 70
    f.skinBgr = {blue, 120, 180};
    track.frames.push_back(f);
  }
  std::vector<glm::dvec3> g = blockWhiteBalance(track, model, 30);
  ASSERT_EQ(g.size(), 90u);
  for (size_t k : {size_t{14}, size_t{44}, size_t{74}}) {
    // At a block's centre, its median: the frame's own fade within half a block.
    const double want = 100.0 / (100 - 30.0 * static_cast<double>(k) / 89);
    EXPECT_NEAR(g[k].x, want, 0.01) << k;
    EXPECT_NEAR(g[k].y, 1.0, kGainTolerance);
  }
  for (size_t k = 1; k < g.size(); ++k) EXPECT_GE(g[k].x, g[k - 1].x - 1e-12) << k;  // no steps back
  // The middle block unmeasured: the sentence's gains there.
  for (size_t k = 30; k < 60; ++k) track.frames[k].found = false;
  g = blockWhiteBalance(track, model, 30);
  EXPECT_NEAR(g[44].x, whiteBalanceGains(track, model).x, 0.005);  // half a frame from the centre
}

}  // namespace
}  // namespace thead::core
