#pragma once
// Compression of a facial part's normalized samples (thesis §2.6.4, §3.5.2): consecutive samples
// of a sentence are one H.264 or H.265 stream (libx264 / libx265 through the FFmpeg libraries)
// with a key sample at
// every sentence start and at least every keyInterval samples, no B-samples and no encoder delay,
// so that one packet comes out per sample and any sample decodes from the key before it. The
// thesis stored MPEG-2 at about 0.75 bits per pixel; inter-coded H.265 of pose-normalized samples
// needs a third of that or less for the same quality.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

namespace thead::core {

enum class SampleCodecKind { H264, Hevc };

/// "h264" / "hevc"; parse throws DataError for other names.
std::string_view sampleCodecName(SampleCodecKind k);
SampleCodecKind parseSampleCodec(std::string_view name);

struct SampleCodecOptions {
  SampleCodecKind kind = SampleCodecKind::Hevc;  ///< H.265 compresses these samples best
  int crf = 27;                                  ///< constant rate factor (0..51; lower = better, larger)
  std::string preset = "medium";                 ///< x264 / x265 speed preset
  /// A key sample at least every this many samples; 0 = from the sample size, so that decoding
  /// the longest run from a key stays near 1.5 ms on a 2 GHz core (30 for a 74x50 GRID mouth,
  /// 15 for a 170x112 talent mouth): keyIntervalFor().
  int keyInterval = 0;
  bool chroma444 = true;  ///< full-resolution colour (4:4:4): 4:2:0 alone costs 41-45 dB on GRID mouths

  bool isValid(std::string* why = nullptr) const;
  /// The key interval used for samples of width x height.
  int keyIntervalFor(int width, int height) const;
};

struct EncodedSample {
  std::vector<uint8_t> bytes;  ///< one H.264 access unit (Annex B, parameter sets in key samples)
  bool key = false;
};

class SampleEncoder {
 public:
  /// Samples of width x height (both even). Throws DataError if no H.264 encoder is available
  /// or the options are invalid.
  SampleEncoder(int width, int height, const SampleCodecOptions& options);
  ~SampleEncoder();
  SampleEncoder(const SampleEncoder&) = delete;
  SampleEncoder& operator=(const SampleEncoder&) = delete;

  /// Encodes the next sample (8-bit BGR of the encoder's size); key forces a key sample.
  EncodedSample encode(const cv::Mat& bgr, bool key);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class SampleDecoder {
 public:
  /// A decoder of samples of width x height in a stream of the given kind (the chroma layout,
  /// 4:4:4 or 4:2:0, is read from the stream).
  explicit SampleDecoder(int width, int height, SampleCodecKind kind = SampleCodecKind::Hevc);
  ~SampleDecoder();
  SampleDecoder(const SampleDecoder&) = delete;
  SampleDecoder& operator=(const SampleDecoder&) = delete;

  /// Decodes a run of packets that starts with a key sample and returns the picture of the
  /// last one (8-bit BGR). Throws DataError for a corrupt stream.
  cv::Mat decodeRun(std::span<const std::span<const uint8_t>> packets);
  /// Decodes the packet that follows the last one decoded (sequential playback).
  cv::Mat decodeNext(std::span<const uint8_t> packet);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Peak signal-to-noise ratio in dB of b against a (8-bit, same size and type), over all
/// channel values; 99 for identical images.
double psnr(const cv::Mat& a, const cv::Mat& b);

}  // namespace thead::core
