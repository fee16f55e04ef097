#pragma once
// Audio as PCM samples: decoding the sound track of any container FFmpeg reads (or WAV/FLAC
// files) at a chosen rate, reading and writing WAV.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "thead/base/Time.h"

namespace thead::core {

/// Interleaved float samples in [-1, 1].
struct AudioBuffer {
  int sampleRate = 16000;  ///< Hz
  int channels = 1;
  std::vector<float> samples;  ///< frameCount() * channels values, interleaved
  /// Where the sound track started on the container's clock relative to video frame 0 (positive:
  /// the audio started later). Decoding with alignToVideo already shifted the samples by this,
  /// so sample 0 is at the time of frame 0; it is kept here for reference. 0 for audio files.
  Seconds offset{0.0};

  int64_t frameCount() const { return channels > 0 ? static_cast<int64_t>(samples.size()) / channels : 0; }
  Seconds duration() const { return Seconds(static_cast<double>(frameCount()) / sampleRate); }
  /// Index of the sample frame at time t (may be out of range).
  int64_t sampleAt(Seconds t) const { return static_cast<int64_t>(t.count() * sampleRate); }
};

struct AudioDecodeOptions {
  int sampleRate = 16000;  ///< Hz of the result (16 kHz mono is what the aligner wants)
  int channels = 1;        ///< 1 = mono mix, 2 = stereo
  /// Shift the samples so that sample 0 is at the time of the file's first video frame
  /// (padding with silence or dropping samples); no effect on files without video.
  bool alignToVideo = true;

  bool isValid(std::string* why = nullptr) const;
};

/// Decodes the (best) audio stream of a media file, resampled. Throws IoError if missing,
/// DataError if there is no audio stream or it can't be decoded.
AudioBuffer decodeAudio(const std::filesystem::path& path, const AudioDecodeOptions& options = {});

/// Reads a WAV, FLAC or other libsndfile format at its own rate and channel count.
AudioBuffer readAudioFile(const std::filesystem::path& path);

/// Writes 16-bit PCM WAV (atomically). Throws IoError.
void writeWav(const std::filesystem::path& path, const AudioBuffer& audio);

/// Resamples and remixes a buffer (linear channel mix, FFmpeg's resampler).
AudioBuffer resample(const AudioBuffer& in, int sampleRate, int channels);

}  // namespace thead::core
