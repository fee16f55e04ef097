#pragma once
// Copies the streams of a media file into another container without re-encoding them.

#include <filesystem>

namespace thead::core {

/// The video and audio streams of `in` (an MP4 of VideoWriter's) written to `out` as MPEG-TS
/// (the container of HLS segments; H.264 in Annex B, AAC in ADTS, as the muxer converts them),
/// under a temporary name renamed when whole. Throws IoError naming the file.
void remuxToMpegTs(const std::filesystem::path& in, const std::filesystem::path& out);

}  // namespace thead::core
