// Blind strips (thead evaluate --strips): the synthesis and the recording one above the other in
// an order the key tells and nothing else does.
#include <set>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/media/VideoWriter.h"
#include "thead/pipeline/BlindStrips.h"

using namespace thead;
using namespace thead::core;
namespace fs = std::filesystem;

namespace {

/// A 2-second video of one flat colour.
void flatVideo(const fs::path& file, cv::Scalar bgr) {
  VideoWriterOptions o;
  o.rate = FrameRate{{25, 1}};
  VideoWriter w(file, 160, 120, o);
  const cv::Mat frame(120, 160, CV_8UC3, bgr);
  for (int i = 0; i < 50; ++i) w.write(frame);
  w.finish();
}

/// A track that found the mouth at the same place in every frame.
FaceTrack mouthTrack(bool found = true) {
  FaceTrack t;
  t.pointNames = {"mouth-left", "mouth-right"};
  for (int i = 0; i < 50; ++i) {
    FaceFrame f;
    f.frame = i, f.found = found, f.points = {{70, 70}, {90, 70}};
    t.frames.push_back(f);
  }
  return t;
}

}  // namespace

TEST(BlindStrips, TheKeySaysWhichStripIsTheSynthesisAndBothOrdersOccur) {
  test::TempDir dir;
  flatVideo(dir / "synth.mp4", {0, 0, 220});   // red
  flatVideo(dir / "record.mp4", {220, 0, 0});  // blue
  std::set<bool> orders;
  for (uint64_t seed = 1; seed <= 12; ++seed) {
    const fs::path pic = dir / ("pair-" + std::to_string(seed) + ".png");
    const BlindStripKey key =
        writeBlindStrips(dir / "synth.mp4", mouthTrack(), dir / "record.mp4", mouthTrack(), "s1", pic, seed);
    EXPECT_EQ(key.sentence, "s1");
    const cv::Mat page = cv::imread(pic.string());
    ASSERT_FALSE(page.empty());
    // Ten frames of 2.4 x 3 mouth widths (20 px), twice the size, 4 px apart; 40 px for the labels.
    EXPECT_EQ(page.cols, 40 + 10 * 96 + 9 * 4);
    EXPECT_EQ(page.rows, 2 * 120 + 12);
    const cv::Vec3b top = page.at<cv::Vec3b>(60, 100), bottom = page.at<cv::Vec3b>(120 + 12 + 60, 100);
    const bool redOnTop = top[2] > top[0];
    EXPECT_EQ(redOnTop, key.synthesisOnTop) << "seed " << seed;
    EXPECT_NE(redOnTop, bottom[2] > bottom[0]);
    orders.insert(key.synthesisOnTop);
  }
  EXPECT_EQ(orders.size(), 2u) << "the order is drawn, not fixed";
}

TEST(BlindStrips, NoMouthInEitherVideoIsAClearError) {
  test::TempDir dir;
  flatVideo(dir / "a.mp4", {0, 0, 220});
  try {
    writeBlindStrips(dir / "a.mp4", mouthTrack(false), dir / "a.mp4", mouthTrack(false), "s1", dir / "p.png", 1);
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("no mouth found"), std::string::npos) << e.what();
  }
  BlindStripOptions bad;
  bad.frames = 0;
  EXPECT_FALSE(bad.isValid());
  EXPECT_THROW(writeBlindStrips(dir / "a.mp4", mouthTrack(), dir / "a.mp4", mouthTrack(), "s1", dir / "p.png", 1, bad),
               DataError);
}
