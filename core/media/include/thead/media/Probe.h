#pragma once
// What a media file holds: container, duration, the video (exact frame count from the index)
// and the audio stream.

#include <filesystem>
#include <optional>
#include <string>

#include "thead/media/VideoReader.h"

namespace thead::core {

struct AudioStreamInfo {
  std::string codec;
  int sampleRate = 0;  ///< Hz
  int channels = 0;
  Seconds duration{0.0};   ///< as the container says
  Seconds startTime{0.0};  ///< on the container's clock
};

struct MediaInfo {
  std::filesystem::path path;
  std::string container;  ///< FFmpeg's format name ("mpeg", "mov,mp4,m4a,3gp,3g2,mj2")
  Seconds duration{0.0};  ///< of the whole file, as the container says
  std::optional<VideoInfo> video;
  std::optional<AudioStreamInfo> audio;
};

/// Probes a file (a video is indexed, which also gives the exact frame count). Throws IoError
/// or DataError like VideoReader::open.
MediaInfo probeMedia(const std::filesystem::path& path, const VideoReaderOptions& options = {});

/// A few lines a person reads: container, duration, video, audio.
std::string describe(const MediaInfo& info);

}  // namespace thead::core
