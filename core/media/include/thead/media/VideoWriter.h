#pragma once
// Writing video: MP4 with H.264 (yuv420p, constant frame rate) and AAC sound, which browsers
// and ffprobe read; and PNG sequences.

#include <filesystem>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "thead/media/Audio.h"
#include "thead/media/Rational.h"

namespace thead::core {

struct VideoWriterOptions {
  FrameRate rate{{30, 1}};        ///< constant frame rate of the output
  int crf = 18;                   ///< H.264 quality, 0 (lossless) .. 51; 18 looks lossless
  std::string preset = "medium";  ///< x264 speed/size trade-off: ultrafast .. veryslow
  int audioBitrate = 128000;      ///< bits per second of the AAC track
  int keyFrameSeconds = 2;        ///< a key frame at least this often (seconds), for seeking players

  bool isValid(std::string* why = nullptr) const;
};

/// Writes frames (and, optionally, a sound track) to an MP4 file. The file appears under its
/// name only when finish() succeeds; until then it is written beside it under a temporary name,
/// removed if the writer is destroyed unfinished.
class VideoWriter {
 public:
  /// width and height in pixels, both even (yuv420p). audio, if given, is muxed alongside and
  /// cut to the video's duration at finish(). Throws DataError for bad sizes or options,
  /// IoError if the file can't be created.
  VideoWriter(const std::filesystem::path& path, int width, int height, const VideoWriterOptions& options = {},
              const AudioBuffer* audio = nullptr);
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  /// Adds the next frame: 8-bit BGR (or gray) of the writer's size.
  void write(const cv::Mat& frame);
  /// Flushes the encoders and writes the file. Throws IoError.
  void finish();
  int64_t framesWritten() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes frames as numbered PNG files: DIR/PREFIX00000.png, DIR/PREFIX00001.png, ...
class PngSequenceWriter {
 public:
  PngSequenceWriter(std::filesystem::path dir, std::string prefix = "frame", int digits = 5);
  /// Writes the next frame and returns its path. Throws IoError.
  std::filesystem::path write(const cv::Mat& frame);
  int64_t framesWritten() const { return next_; }

 private:
  std::filesystem::path dir_;
  std::string prefix_;
  int digits_;
  int64_t next_ = 0;
};

}  // namespace thead::core
