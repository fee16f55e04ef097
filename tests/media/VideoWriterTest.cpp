#include <cmath>
#include <fstream>
#include <tuple>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/media/VideoReader.h"
#include "thead/media/VideoWriter.h"

using namespace thead::core;
using thead::test::TempDir;

namespace {
cv::Mat pattern(int i, int w = 320, int h = 240) {
  cv::Mat m(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.at<cv::Vec3b>(y, x) = cv::Vec3b((x + i * 4) & 255, (y * 2) & 255, (x + y) & 255);
  cv::circle(m, {40 + i * 4, 120}, 30, cv::Scalar(255, 255, 255), cv::FILLED);
  return m;
}
std::string ffprobe(const std::filesystem::path& f, const std::string& args) {
  return thead::test::runCommand("ffprobe -v error " + args + " '" + f.string() + "'").output;
}
bool haveFfprobe() { return thead::test::runCommand("command -v ffprobe").status == 0; }
/// dB at crf 18; the pattern's colour changes every pixel, so 4:2:0 chroma subsampling alone
/// costs about 32 dB.
constexpr double kMinPsnr = 30.0;
}  // namespace

TEST(VideoWriter, Mp4ThatFfprobeAndOurReaderAgreeOn) {
  TempDir dir;
  AudioBuffer tone;
  tone.sampleRate = 16000;
  for (int i = 0; i < 16000 * 3; ++i) tone.samples.push_back(0.3f * std::sin(2 * M_PI * 440 * i / 16000.0));
  VideoWriterOptions o;
  o.rate = FrameRate{{25, 1}};
  VideoWriter w(dir / "out.mp4", 320, 240, o, &tone);
  for (int i = 0; i < 50; ++i) w.write(pattern(i));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.mp4"));  // not there until finished
  w.finish();
  ASSERT_TRUE(std::filesystem::exists(dir / "out.mp4"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.mp4.part"));

  if (haveFfprobe()) {
    EXPECT_EQ(ffprobe(dir / "out.mp4",
                      "-select_streams v:0 -count_frames -show_entries "
                      "stream=codec_name,profile,pix_fmt,width,height,r_frame_rate,nb_read_frames "
                      "-of default=nw=1"),
              "codec_name=h264\nprofile=High\nwidth=320\nheight=240\npix_fmt=yuv420p\nr_frame_rate=25/1\n"
              "nb_read_frames=50\n");
    EXPECT_EQ(ffprobe(dir / "out.mp4",
                      "-select_streams a:0 -show_entries stream=codec_name,sample_rate -of "
                      "default=nw=1"),
              "codec_name=aac\nsample_rate=16000\n");
    double duration = std::stod(ffprobe(dir / "out.mp4", "-show_entries format=duration -of csv=p=0"));
    EXPECT_NEAR(duration, 2.0, 0.07);  // audio cut to the video's 2 s (AAC frames are 64 ms)
  }
  // faststart: the index (moov) comes before the media data, so a browser plays at once.
  std::string bytes = thead::test::readBytes(dir / "out.mp4");
  EXPECT_LT(bytes.find("moov"), bytes.find("mdat"));

  auto r = VideoReader::open(dir / "out.mp4");
  ASSERT_EQ(r->frameCount(), 50);
  for (int i : {0, 17, 49}) EXPECT_GT(cv::PSNR(r->frame(i), pattern(i)), kMinPsnr) << i;
}

/// Four flat colours, one a quadrant: skin, a saturated red, green and blue (BGR).
cv::Mat colourQuadrants(int w, int h) {
  cv::Mat m(h, w, CV_8UC3);
  const cv::Vec3b c[4] = {{110, 140, 200}, {40, 40, 210}, {50, 190, 60}, {200, 70, 40}};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.at<cv::Vec3b>(y, x) = c[(y >= h / 2) * 2 + (x >= w / 2)];
  return m;
}

/// The largest difference (grey levels, any channel) between the quadrants' centres of a and b.
double quadrantError(const cv::Mat& a, const cv::Mat& b) {
  double worst = 0;
  for (int q = 0; q < 4; ++q) {
    const cv::Rect r((q % 2) * a.cols / 2 + a.cols / 8, (q / 2) * a.rows / 2 + a.rows / 8, a.cols / 4, a.rows / 4);
    const cv::Scalar ma = cv::mean(a(r)), mb = cv::mean(b(r));
    for (int ch = 0; ch < 3; ++ch) worst = std::max(worst, std::abs(ma[ch] - mb[ch]));
  }
  return worst;
}

// A player decodes with the matrix the stream is tagged with; the frames must be converted with
// that matrix (they were converted with BT.601 and tagged BT.709: skin showed pinker, a saturated
// red 22 grey levels off in a browser).
TEST(VideoWriter, ColoursAPlayerShowsAreTheColoursWritten) {
  constexpr double kLevels = 4;  // 8-bit levels, any channel (measured 2-3; converted and tagged apart: 22)
  for (const auto& [w, h, tag] : {std::tuple{320, 240, "smpte170m"}, std::tuple{1280, 720, "bt709"}}) {
    SCOPED_TRACE(std::to_string(w) + "x" + std::to_string(h));
    TempDir dir;
    VideoWriterOptions o;
    o.rate = FrameRate{{25, 1}};
    const cv::Mat frame = colourQuadrants(w, h);
    {
      VideoWriter v(dir / "c.mp4", w, h, o);
      for (int i = 0; i < 3; ++i) v.write(frame);
      v.finish();
    }
    auto r = VideoReader::open(dir / "c.mp4");
    EXPECT_LT(quadrantError(r->frame(1), frame), kLevels) << "our reader";
    if (!haveFfprobe()) continue;
    EXPECT_EQ(
        ffprobe(dir / "c.mp4", "-select_streams v:0 -show_entries stream=color_space,color_range -of default=nw=1"),
        std::string("color_range=tv\ncolor_space=") + tag + "\n");
    const auto raw = dir / "c.bgr";
    ASSERT_EQ(thead::test::runCommand("ffmpeg -v error -i '" + (dir / "c.mp4").string() +
                                      "' -frames:v 1 -f rawvideo -pix_fmt bgr24 '" + raw.string() + "'")
                  .status,
              0);
    std::string bytes = thead::test::readBytes(raw);
    ASSERT_EQ(bytes.size(), static_cast<size_t>(w * h * 3));
    const cv::Mat shown(h, w, CV_8UC3, bytes.data());
    EXPECT_LT(quadrantError(shown, frame), kLevels) << "as ffmpeg (a player honouring the tag) shows it";
  }
}

// A camcorder's SD video tagged BT.709 (or a full-range one) is read with its own matrix and
// range, as a player shows it, not with swscale's BT.601 video-range default.
TEST(VideoReader, DecodesWithTheMatrixAndRangeTheStreamIsTaggedWith) {
  if (!haveFfprobe()) GTEST_SKIP() << "ffmpeg not installed";
  constexpr double kLevels = 6;  // ffmpeg's own conversion and H.264: 4 measured; read as BT.601: 22
  TempDir dir;
  const cv::Mat frame = colourQuadrants(320, 240);
  const auto raw = dir / "in.bgr";
  {
    std::ofstream f(raw, std::ios::binary);
    for (int i = 0; i < 3; ++i) f.write(reinterpret_cast<const char*>(frame.data), frame.total() * 3);
  }
  for (const std::string range : {"tv", "pc"}) {
    SCOPED_TRACE(range);
    const auto mp4 = dir / ("709-" + range + ".mp4");
    ASSERT_EQ(thead::test::runCommand("ffmpeg -v error -f rawvideo -pix_fmt bgr24 -s 320x240 -r 25 -i '" +
                                      raw.string() + "' -vf scale=out_color_matrix=bt709:out_range=" + range +
                                      " -colorspace bt709 -color_range " + range +
                                      " -pix_fmt yuv420p -c:v libx264 -crf 18 '" + mp4.string() + "'")
                  .status,
              0);
    auto r = VideoReader::open(mp4);
    EXPECT_LT(quadrantError(r->frame(1), frame), kLevels);
  }
}

TEST(VideoWriter, BadSizesAndFramesAreClearErrorsAndLeaveNoFile) {
  TempDir dir;
  EXPECT_THROW(VideoWriter(dir / "odd.mp4", 321, 240), DataError);
  VideoWriterOptions bad;
  bad.preset = "warp";
  EXPECT_THROW(VideoWriter(dir / "p.mp4", 320, 240, bad), DataError);
  {
    VideoWriter w(dir / "a.mp4", 320, 240);
    EXPECT_THROW(w.write(pattern(0, 160, 120)), DataError);
    w.write(pattern(0));
  }  // destroyed unfinished
  EXPECT_FALSE(std::filesystem::exists(dir / "a.mp4"));
  EXPECT_FALSE(std::filesystem::exists(dir / "a.mp4.part"));
  EXPECT_THROW(VideoWriter(dir / "no/such/folder/x.mp4", 320, 240), IoError);
}

TEST(PngSequence, WritesFramesTheReaderReadsBack) {
  TempDir dir;
  PngSequenceWriter w(dir / "seq");
  for (int i = 0; i < 5; ++i) w.write(pattern(i, 64, 48));
  EXPECT_TRUE(std::filesystem::exists(dir / "seq/frame00004.png"));
  auto r = VideoReader::open(dir / "seq");
  ASSERT_EQ(r->frameCount(), 5);
  EXPECT_EQ(cv::norm(r->frame(3), pattern(3, 64, 48), cv::NORM_INF), 0.0);
  auto p = VideoReader::open(dir / "seq/frame%05d.png");
  EXPECT_EQ(p->frameCount(), 5);
}
