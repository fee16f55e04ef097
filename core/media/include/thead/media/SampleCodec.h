#pragma once
// Compression of a facial part's normalized samples (thesis §2.6.4, §3.5.2): consecutive samples
// of a sentence are one H.264 stream (libx264 through the FFmpeg libraries) with a key sample at
// every sentence start and at least every keyInterval samples, no B-samples and no encoder delay,
// so that one packet comes out per sample and any sample decodes from the key before it. The
// thesis stored MPEG-2 at about 0.75 bits per pixel; inter-coded H.264 of pose-normalized samples
// needs about a third of that for the same quality.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace thead::core {

struct SampleCodecOptions {
  int crf = 21;                  ///< x264 constant rate factor (0..51; lower = better, larger)
  std::string preset = "medium"; ///< x264 speed preset
  int keyInterval = 15;          ///< a key sample at least every this many samples (random access cost)
  bool chroma444 = false;        ///< full-resolution colour (4:4:4) instead of 4:2:0

  bool isValid(std::string* why = nullptr) const;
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
  SampleDecoder(int width, int height, bool chroma444);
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
