#pragma once
// Copies the streams of a media file into another container without re-encoding them, and
// writes speech as Opus.

#include <filesystem>

namespace thead::core {

/// The video and audio streams of `in` (an MP4 of VideoWriter's) written to `out` as MPEG-TS
/// (the container of HLS segments; H.264 in Annex B, AAC in ADTS, as the muxer converts them),
/// under a temporary name renamed when whole. Throws IoError naming the file.
void remuxToMpegTs(const std::filesystem::path& in, const std::filesystem::path& out);

}  // namespace thead::core

namespace thead::core {

struct AudioBuffer;

/// Writes speech as Opus in an Ogg file (libopus through libavcodec; mono, 16 kHz kept, other
/// rates resampled to 48 kHz), atomically: the help-desk agent's audio, a few kbit/s. bitrate in
/// bits per second (default 24000). Throws DataError without an Opus encoder, IoError naming the file.
void writeOpus(const std::filesystem::path& path, const AudioBuffer& audio, int bitrate = 24000);

}  // namespace thead::core
