#pragma once
// Internal: the VideoReader implementations.
#include "thead/media/VideoReader.h"

namespace thead::core::detail {

std::unique_ptr<VideoReader> openFfmpegVideo(const std::filesystem::path& path, const VideoReaderOptions& options);
std::unique_ptr<VideoReader> openImageSequence(const std::filesystem::path& path, const VideoReaderOptions& options);
/// True if the path names an image folder or an image pattern rather than a video file.
bool isImageSequence(const std::filesystem::path& path);

}  // namespace thead::core::detail
