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

TEST(BlindStrips, AnotherSetStartsElsewhereAtTheSameMomentInBothStrips) {
  // Frames whose grey level is their index: a cell's grey says which frame it shows.
  test::TempDir dir;
  for (const char* name : {"synth.mp4", "record.mp4"}) {
    VideoWriterOptions vo;
    vo.rate = FrameRate{{25, 1}};
    VideoWriter w(dir / name, 160, 120, vo);
    for (int i = 0; i < 100; ++i) w.write(cv::Mat(120, 160, CV_8UC3, cv::Scalar::all(2 * i + 20)));
    w.finish();
  }
  auto firstCells = [&](uint64_t orderSeed) {
    BlindStripOptions o;
    o.orderSeed = orderSeed;
    const fs::path pic = dir / ("set-" + std::to_string(orderSeed) + ".png");
    writeBlindStrips(dir / "synth.mp4", mouthTrack(), dir / "record.mp4", mouthTrack(), "s1", pic, 3, o);
    const cv::Mat page = cv::imread(pic.string());
    return std::pair<int, int>(page.at<cv::Vec3b>(60, 100)[1], page.at<cv::Vec3b>(120 + 12 + 60, 100)[1]);
  };
  const auto first = firstCells(0);
  EXPECT_NEAR(first.first, 2 * 10 + 20, 3) << "the default set starts 0.4 s in (frame 10)";
  std::set<int> starts;
  for (uint64_t set = 1; set <= 6; ++set) {
    const auto cells = firstCells(set);
    EXPECT_NEAR(cells.first, cells.second, 3) << "both strips of a pair show the same moment";
    // Ten frames span 1.44 s; the last frame starts at 3.96 s: a start from 0.4 s to 2.52 s
    // (frames 10 to 63).
    EXPECT_GE(cells.first, 2 * 10 + 20 - 3);
    EXPECT_LE(cells.first, 2 * 63 + 20 + 3);
    starts.insert(cells.first / 8);
  }
  EXPECT_GE(starts.size(), 3u) << "other sets start elsewhere";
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
