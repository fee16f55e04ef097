#include <cmath>

#include <gtest/gtest.h>

#include "MediaTestFiles.h"
#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/media/Audio.h"

using namespace thead::core;
using thead::test::TempDir;

namespace {
/// Frequency from the count of upward zero crossings over the buffer (first channel).
double dominantFrequency(const AudioBuffer& a, Seconds from, Seconds to) {
  int64_t b = a.sampleAt(from), e = std::min(a.sampleAt(to), a.frameCount());
  int crossings = 0;
  for (int64_t i = b + 1; i < e; ++i)
    if (a.samples[(i - 1) * a.channels] < 0 && a.samples[i * a.channels] >= 0) ++crossings;
  return crossings / (static_cast<double>(e - b) / a.sampleRate);
}
double rms(const AudioBuffer& a, Seconds from, Seconds to) {
  int64_t b = a.sampleAt(from), e = std::min(a.sampleAt(to), a.frameCount());
  double s = 0;
  for (int64_t i = b; i < e; ++i) s += a.samples[i * a.channels] * a.samples[i * a.channels];
  return std::sqrt(s / std::max<int64_t>(1, e - b));
}
constexpr double kToneTolerance = 5.0;      ///< Hz, for a 440 Hz tone measured over >1 s
constexpr double kDurationTolerance = 0.1;  ///< s: codec frame padding
constexpr double kCodecFrame = 0.07;        ///< s: one AAC/MP2 frame and resampler delay
constexpr double kAacPriming = 0.07;        ///< s: one AAC frame at 16 kHz, and rounding
constexpr double kToneRms = 0.08;           ///< lavfi's sine has amplitude 1/8: RMS 0.088
}  // namespace

TEST(Audio, DecodesTheSoundTrackOfEveryContainerTo16kMono) {
  const auto& videos = thead::test::generatedVideos();
  if (videos.empty()) GTEST_SKIP() << "ffmpeg is not installed";
  for (const auto& v : videos) {
    if (v.name == "png-sequence") continue;
    AudioDecodeOptions raw;
    raw.alignToVideo = false;  // as the ffmpeg program decodes it
    AudioBuffer a = decodeAudio(v.path, raw);
    EXPECT_EQ(a.sampleRate, 16000);
    EXPECT_EQ(a.channels, 1);
    EXPECT_NEAR(a.duration().count(), 2.4, kDurationTolerance) << v.name;
    // The same number of samples as the ffmpeg program decodes (within one codec frame).
    auto r = thead::test::runCommand("ffmpeg -v error -i '" + v.path.string() + "' -f s16le -ac 1 -ar 16000 - | wc -c");
    double ffmpegSeconds = std::stod(r.output) / 2 / 16000;
    EXPECT_NEAR(a.duration().count(), ffmpegSeconds, kCodecFrame) << v.name;
    EXPECT_NEAR(dominantFrequency(a, Seconds(0.5), Seconds(2.0)), 440.0, kToneTolerance) << v.name;
  }
}

TEST(Audio, SampleZeroIsAtFrameZeroAndTheOffsetIsKept) {
  if (!thead::test::haveFfmpeg()) GTEST_SKIP() << "ffmpeg is not installed";
  TempDir dir;
  auto file = dir / "late.mp4";
  // The sound starts 0.5 s after the first frame.
  auto r = thead::test::runCommand(
      "ffmpeg -v error -y -f lavfi -i testsrc=size=160x120:rate=25 -itsoffset 0.5 -f lavfi -i "
      "sine=frequency=440:sample_rate=16000 -t 3 -c:v libx264 -preset ultrafast -c:a aac '" +
      file.string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  AudioBuffer aligned = decodeAudio(file);
  // The AAC encoder's priming frame (1024 samples = 64 ms) makes the container start the track
  // at 0.436 s; ffprobe says the same.
  EXPECT_NEAR(aligned.offset.count(), 0.5, kAacPriming);
  EXPECT_LT(rms(aligned, Seconds(0.0), Seconds(0.40)), 0.01);  // silence before the sound starts
  EXPECT_GT(rms(aligned, Seconds(0.6), Seconds(1.5)), kToneRms);
  AudioDecodeOptions raw;
  raw.alignToVideo = false;
  AudioBuffer unaligned = decodeAudio(file, raw);
  EXPECT_GT(rms(unaligned, Seconds(0.1), Seconds(0.4)), kToneRms);  // the tone from its own first sample
}

TEST(Audio, WavAndFlacRoundTrip) {
  TempDir dir;
  AudioBuffer a;
  a.sampleRate = 22050;
  a.channels = 2;
  for (int i = 0; i < 22050; ++i) {
    float v = 0.5f * std::sin(2 * M_PI * 300 * i / 22050.0);
    a.samples.push_back(v);
    a.samples.push_back(-v);
  }
  writeWav(dir / "a.wav", a);
  AudioBuffer b = readAudioFile(dir / "a.wav");
  ASSERT_EQ(b.frameCount(), a.frameCount());
  EXPECT_EQ(b.sampleRate, 22050);
  EXPECT_EQ(b.channels, 2);
  double maxErr = 0;
  for (size_t i = 0; i < a.samples.size(); ++i)
    maxErr = std::max(maxErr, std::abs(double(a.samples[i] - b.samples[i])));
  EXPECT_LT(maxErr, 1.0 / 32768 + 1e-6);  // 16-bit quantization
  // decodeAudio reads WAV too, resampled and mixed to mono (the channels cancel).
  AudioBuffer mono = decodeAudio(dir / "a.wav");
  EXPECT_EQ(mono.sampleRate, 16000);
  EXPECT_NEAR(mono.duration().count(), 1.0, 0.01);
  EXPECT_LT(rms(mono, Seconds(0.1), Seconds(0.9)), 0.01);
  if (thead::test::haveFfmpeg()) {
    auto r = thead::test::runCommand("ffmpeg -v error -y -i '" + (dir / "a.wav").string() + "' '" +
                                     (dir / "a.flac").string() + "'");
    ASSERT_EQ(r.status, 0);
    AudioBuffer f = readAudioFile(dir / "a.flac");
    EXPECT_EQ(f.frameCount(), a.frameCount());
    EXPECT_NEAR(dominantFrequency(f, Seconds(0.1), Seconds(0.9)), 300.0, kToneTolerance);
  }
}

TEST(Audio, GridClipSoundTrack) {
  THEAD_REQUIRE_SHARED_DATA(clip, "grid/s1/bbaf2n.mpg");
  AudioBuffer a = decodeAudio(clip);
  EXPECT_EQ(a.sampleRate, 16000);
  EXPECT_NEAR(a.duration().count(), 2.95, 0.06);
  EXPECT_NEAR(a.offset.count(), 0.0, 0.05);
  // Speech is louder than the leading silence (the first word starts at 0.95 s per the alignment).
  EXPECT_GT(rms(a, Seconds(1.0), Seconds(2.0)), 3 * rms(a, Seconds(0.1), Seconds(0.6)));
}

TEST(Audio, BadInput) {
  TempDir dir;
  thead::test::writeBytes(dir / "x.wav", "RIFF nonsense");
  EXPECT_THROW(readAudioFile(dir / "x.wav"), DataError);
  EXPECT_THROW(readAudioFile(dir / "missing.wav"), IoError);
  EXPECT_THROW(decodeAudio(dir / "x.wav"), DataError);
  AudioDecodeOptions o;
  o.channels = 5;
  EXPECT_FALSE(o.isValid());
  const auto& videos = thead::test::generatedVideos();
  for (const auto& v : videos)
    if (v.name == "png-sequence") EXPECT_THROW(decodeAudio(v.path / "f0001.png"), DataError);
}
