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
  // Measured on frames already balanced by the track's gains: the gains of the recording.
  track.colourGains = {1.25, 1, 1};
  g = whiteBalanceGains(track, model);
  EXPECT_NEAR(g.x, 100.0 / 64, kGainTolerance);
  // Kept within 0.5..2.
  track.colourGains = {4, 1, 1};
  EXPECT_NEAR(whiteBalanceGains(track, model).x, 2.0, kGainTolerance);
  // Fewer than five frames measured, or no reference: no change.
  track.frames.resize(4);
  EXPECT_EQ(whiteBalanceGains(track, model), glm::dvec3(1.0));
  track.frames.resize(10, track.frames.front());
  model.skinReferenceBgr = glm::dvec3(std::nan(""));
  EXPECT_EQ(whiteBalanceGains(track, model), glm::dvec3(1.0));
}

}  // namespace
}  // namespace thead::core
