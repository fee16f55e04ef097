#include <cmath>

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
