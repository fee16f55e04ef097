// A long recording analysed in one piece: tracking must not carry a frame for minutes. Sixteen
// GRID s1 sentences in one file (48 s; the head jumps a little at each cut, as after a pause in
// a long take) are found as often as the sentences analysed one by one.
#include <algorithm>
#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>

#include "GridSession.h"
#include "TestSupport.h"
#include "thead/analysis/FaceAnalysis.h"
#include "thead/analysis/SessionAnalysis.h"
#include "thead/base/Progress.h"
#include "thead/model/GenericHead.h"
#include "thead/session/Import.h"
#include "thead/session/Session.h"

namespace thead::core {
namespace {

// The share of frames with the face found. GRID s1's sentences one by one: 99.8% (docs/results.md);
// this file: 99.7% (ten minutes of it: 99.65%); before the tracking was bounded, 28% of ten minutes.
constexpr double kFoundShare = 0.98;

TEST(LongVideo, SixteenSentencesInOneFileAreFoundAsOftenAsEachAlone) {
  THEAD_REQUIRE_SHARED_DATA(grid, "grid/s1");
  test::TempDir dir;
  std::vector<std::filesystem::path> clips;
  for (const auto& e : std::filesystem::directory_iterator(grid))
    if (e.path().extension() == ".mpg") clips.push_back(e.path());
  std::sort(clips.begin(), clips.end());
  clips.resize(16);
  {
    std::ofstream list(dir / "clips.txt");
    for (const auto& c : clips) list << "file '" << c.string() << "'\n";
  }
  const auto made = test::runCommand("ffmpeg -nostdin -loglevel error -y -f concat -safe 0 -i '" +
                                     (dir / "clips.txt").string() + "' -c copy '" + (dir / "long.mpg").string() + "'");
  ASSERT_EQ(made.status, 0) << made.output;
  const Session s = test::importGridSentences(grid, dir / "g", {"bbaf2n"});  // the training file's frame
  AnalysisTraining tr = AnalysisTraining::read(test::sourceDir() / "resources/talents/grid-s1-training.json");
  tr.sampleRegions(s);
  ASSERT_FALSE(tr.frames.empty());
  const FaceModel model = FaceModel::train(tr, buildGenericHead().landmarkPositions(poseFeatures()));
  const cv::Mat& image = tr.frames.front().image;
  const CameraIntrinsics camera = CameraIntrinsics::talentDefault(image.cols, image.rows);
  const VideoAnalysisResult r = analyzeVideo(dir / "long.mpg", model, camera);
  const auto frames = static_cast<int64_t>(r.track.frames.size());
  std::printf("%zu sentences in one file: the face found in %lld of %lld frames, the mouth in %lld\n", clips.size(),
              static_cast<long long>(r.found), static_cast<long long>(frames),
              static_cast<long long>(r.foundWithMouth));
  EXPECT_EQ(frames, 16 * 75);
  EXPECT_GE(static_cast<double>(r.found) / static_cast<double>(frames), kFoundShare);
}

}  // namespace
}  // namespace thead::core
