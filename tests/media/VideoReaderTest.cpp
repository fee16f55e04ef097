// Frame-exact random access: every frame reached in random order equals the same frame of a
// sequential decode, pixel for pixel, for every container and codec we claim, for real GRID
// clips, and for damaged files.
#include <algorithm>
#include <random>

#include <gtest/gtest.h>

#include "MediaTestFiles.h"
#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/media/VideoReader.h"

using namespace thead::core;
using thead::test::TempDir;

namespace {

std::vector<cv::Mat> sequentialFrames(VideoReader& r) {
  std::vector<cv::Mat> out;
  for (int64_t i = 0; i < r.frameCount(); ++i) out.push_back(r.frame(i));
  return out;
}

/// Visits every frame in a shuffled order, then backwards, comparing with the sequential decode.
void expectRandomAccessMatches(VideoReader& r, const std::vector<cv::Mat>& reference, unsigned seed) {
  std::vector<int64_t> order(reference.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int64_t>(i);
  std::shuffle(order.begin(), order.end(), std::mt19937(seed));
  for (size_t i = order.size(); i-- > 0;) order.push_back(static_cast<int64_t>(i));
  for (int64_t n : order) {
    cv::Mat f = r.frame(n);
    ASSERT_EQ(f.size(), reference[n].size()) << "frame " << n;
    ASSERT_EQ(cv::norm(f, reference[n], cv::NORM_INF), 0.0) << r.info().path << " frame " << n;
  }
}

}  // namespace

class GeneratedVideoTest : public ::testing::TestWithParam<size_t> {};

TEST_P(GeneratedVideoTest, RandomAccessIsFrameExact) {
  const auto& videos = thead::test::generatedVideos();
  if (videos.empty()) GTEST_SKIP() << "ffmpeg is not installed";
  ASSERT_LT(GetParam(), videos.size()) << "a test video could not be generated";
  const auto& v = videos[GetParam()];
  TempDir idx;
  VideoReaderOptions o;
  o.indexDir = idx.path();
  auto first = VideoReader::open(v.path, o);
  EXPECT_EQ(first->frameCount(), v.frames) << v.name;
  EXPECT_FALSE(first->info().indexFromCache);
  std::vector<cv::Mat> reference = sequentialFrames(*first);
  // A second open uses the saved index.
  auto second = VideoReader::open(v.path, o);
  if (v.name != "png-sequence") {
    EXPECT_TRUE(second->info().indexFromCache) << v.name;
    EXPECT_TRUE(std::filesystem::exists(second->indexPath()));
  }
  ASSERT_NO_FATAL_FAILURE(expectRandomAccessMatches(*second, reference, 7));
  EXPECT_THROW(second->frame(v.frames), DataError);
  EXPECT_THROW(second->frame(-1), DataError);
}

namespace {
std::string generatedName(const ::testing::TestParamInfo<size_t>& i) {
  static const char* names[] = {"mpeg1_ps", "mpeg2_ps",  "mpeg2_ts_offset", "h264_mp4",
                                "h264_mkv", "mpeg4_avi", "png_sequence"};
  return names[i.param];
}
}  // namespace

INSTANTIATE_TEST_SUITE_P(Formats, GeneratedVideoTest, ::testing::Range<size_t>(0, 7), generatedName);

TEST(VideoReader, FrameCountAgreesWithFfprobe) {
  const auto& videos = thead::test::generatedVideos();
  if (videos.empty()) GTEST_SKIP() << "ffmpeg is not installed";
  TempDir idx;
  for (const auto& v : videos) {
    if (v.name == "png-sequence") continue;
    auto r = thead::test::runCommand(
        "ffprobe -v error -select_streams v:0 -count_frames -show_entries "
        "stream=nb_read_frames -of default=nw=1:nk=1 '" +
        v.path.string() + "'");
    VideoReaderOptions o;
    o.indexDir = idx.path();
    std::string count = r.output.substr(0, r.output.find('\n'));  // Matroska repeats it from its tags
    EXPECT_EQ(std::to_string(VideoReader::open(v.path, o)->frameCount()), count) << v.name;
  }
}

TEST(VideoReader, StartTimeOfAFileThatStartsLate) {
  const auto& videos = thead::test::generatedVideos();
  auto it = std::find_if(videos.begin(), videos.end(), [](const auto& v) { return v.name == "mpeg2-ts-offset"; });
  if (it == videos.end()) GTEST_SKIP() << "ffmpeg is not installed";
  TempDir idx;
  auto r = VideoReader::open(it->path, {idx.path()});
  EXPECT_GE(r->info().startTime.count(), 10.0);
  EXPECT_LT(r->info().startTime.count(), 12.0);
  EXPECT_NEAR(r->index()->timeOf(25).count(), 1.0, 1e-6);  // frame times count from frame 0
}

TEST(VideoReader, ChangedFileRebuildsItsIndex) {
  const auto& videos = thead::test::generatedVideos();
  if (videos.empty()) GTEST_SKIP() << "ffmpeg is not installed";
  TempDir dir;
  auto copy = dir / "v.mpg";
  std::filesystem::copy_file(videos[0].path, copy);
  { VideoReader::open(copy); }  // index beside the file
  EXPECT_TRUE(std::filesystem::exists(dir / "v.mpg.thmap"));
  EXPECT_TRUE(VideoReader::open(copy)->info().indexFromCache);
  std::filesystem::last_write_time(copy, std::filesystem::last_write_time(copy) + std::chrono::seconds(5));
  EXPECT_FALSE(VideoReader::open(copy)->info().indexFromCache);
}

TEST(VideoReader, RealGridClipsAreFrameExact) {
  THEAD_REQUIRE_SHARED_DATA(dir, "grid/s1");
  std::vector<std::filesystem::path> clips;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".mpg") clips.push_back(e.path());
  std::sort(clips.begin(), clips.end());
  ASSERT_EQ(clips.size(), 400u);
  TempDir idx;
  int checked = 0;
  for (size_t i = 0; i < clips.size(); i += 25) {  // 16 clips spread over the corpus
    auto seq = VideoReader::open(clips[i], {idx.path()});
    EXPECT_EQ(seq->frameCount(), 75) << clips[i];
    EXPECT_EQ(seq->info().width, 360);
    EXPECT_EQ(seq->info().height, 288);
    EXPECT_TRUE(seq->info().hasAudio);
    auto reference = sequentialFrames(*seq);
    auto rnd = VideoReader::open(clips[i], {idx.path()});
    ASSERT_NO_FATAL_FAILURE(expectRandomAccessMatches(*rnd, reference, static_cast<unsigned>(i)));
    ++checked;
  }
  EXPECT_EQ(checked, 16);
}

TEST(VideoReader, OtherGridSpeakersAreFrameExact) {
  THEAD_REQUIRE_SHARED_DATA(dir, "grid/other-speakers");
  TempDir idx;
  int checked = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() != ".mpg") continue;
    auto seq = VideoReader::open(e.path(), {idx.path()});
    EXPECT_GT(seq->frameCount(), 50) << e.path();
    auto reference = sequentialFrames(*seq);
    auto rnd = VideoReader::open(e.path(), {idx.path()});
    ASSERT_NO_FATAL_FAILURE(expectRandomAccessMatches(*rnd, reference, 11));
    ++checked;
  }
  EXPECT_EQ(checked, 4);
}

TEST(VideoReader, TruncatedClipReadsWhatIsThereAndSaysWhereItEnds) {
  THEAD_REQUIRE_SHARED_DATA(grid, "grid/s1/bbaf2n.mpg");
  TempDir dir;
  std::string bytes = thead::test::readBytes(grid);
  thead::test::writeBytes(dir / "half.mpg", bytes.substr(0, bytes.size() / 2));
  auto r = VideoReader::open(dir / "half.mpg");
  EXPECT_GT(r->frameCount(), 25);
  EXPECT_LT(r->frameCount(), 50);
  auto reference = sequentialFrames(*r);
  ASSERT_NO_FATAL_FAILURE(expectRandomAccessMatches(*r, reference, 3));
  try {
    r->frame(70);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_EQ(e.context().frame, 70);
    EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("half.mpg"), std::string::npos) << e.what();
  }
}

TEST(VideoReader, CorruptBytesGiveFramesOrClearErrorsNeverACrash) {
  THEAD_REQUIRE_SHARED_DATA(grid, "grid/s1/bbaf2n.mpg");
  TempDir dir;
  std::string bytes = thead::test::readBytes(grid);
  std::mt19937 rng(42);
  for (int i = 0; i < 200; ++i) bytes[rng() % bytes.size()] ^= static_cast<char>(1 + rng() % 255);
  thead::test::writeBytes(dir / "flipped.mpg", bytes);
  std::unique_ptr<VideoReader> r;
  try {
    r = VideoReader::open(dir / "flipped.mpg");
  } catch (const DataError& e) {
    SUCCEED() << "refused with: " << e.what();
    return;
  }
  EXPECT_GT(r->frameCount(), 0);
  int good = 0;
  for (int64_t n = r->frameCount() - 1; n >= 0; --n) {
    try {
      cv::Mat f = r->frame(n);
      EXPECT_EQ(f.cols, 360);
      ++good;
    } catch (const DataError& e) {
      EXPECT_EQ(e.context().frame, n);
    }
  }
  EXPECT_GT(good, 0);
}

TEST(VideoReader, NotAVideoIsAClearError) {
  TempDir dir;
  thead::test::writeBytes(dir / "text.mpg", "this is not a video, just text\n");
  thead::test::writeBytes(dir / "empty.mp4", "");
  for (const char* name : {"text.mpg", "empty.mp4"}) {
    try {
      VideoReader::open(dir / name);
      ADD_FAILURE() << name;
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(VideoReader::open(dir / "missing.mpg"), IoError);
  std::filesystem::create_directories(dir / "noimages");
  EXPECT_THROW(VideoReader::open(dir / "noimages"), DataError);
}

TEST(VideoReader, FramesLargerThan8KAreRefusedBeforeOneIsDecoded) {
  // A frame 16384 pixels wide (H.264 allows it; FFmpeg decodes it): a recording no talking head
  // needs, whose frames the analysis would hold many of. Refused with the size and what to do.
  TempDir dir;
  const auto made = thead::test::runCommand(
      "ffmpeg -loglevel error -y -f lavfi -i color=black:s=16384x64:r=25 -t 0.2 "
      "-c:v libx264 -preset ultrafast -pix_fmt yuv420p '" +
      (dir / "wide.mp4").string() + "'");
  ASSERT_EQ(made.status, 0) << made.output;
  try {
    VideoReader::open(dir / "wide.mp4");
    ADD_FAILURE() << "no error";
  } catch (const DataError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("wide.mp4"), std::string::npos) << what;
    EXPECT_NE(what.find("16384x64 pixels"), std::string::npos) << what;
    EXPECT_NE(what.find("scale it down"), std::string::npos) << what;
  }
  // 8K itself is read.
  const auto k8 = thead::test::runCommand(
      "ffmpeg -loglevel error -y -f lavfi -i color=black:s=8192x64:r=25 -t 0.2 "
      "-c:v libx264 -preset ultrafast -pix_fmt yuv420p '" +
      (dir / "8k.mp4").string() + "'");
  ASSERT_EQ(k8.status, 0) << k8.output;
  EXPECT_EQ(VideoReader::open(dir / "8k.mp4")->frame(0).cols, 8192);
}
