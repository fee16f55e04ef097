#pragma once
// The index of a video file, like the thesis's .map file (§2.4.6, Fig. 2.11): for every frame
// in display order its type, its place in decode order, the frames it depends on, its
// timestamp and the byte position of its packet. Built once by decoding the whole file; saved
// beside the file (or in a cache folder) so later opens need no scan.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "thead/media/Rational.h"

namespace thead::core {

enum class FrameType : char { I = 'I', P = 'P', B = 'B', Other = '?' };

/// One frame, in display order.
struct FrameEntry {
  int64_t pts = 0;          ///< presentation timestamp (best effort), in the stream's time base
  int64_t position = -1;    ///< byte offset of the frame's packet in the file (-1: unknown)
  int32_t decodeIndex = 0;  ///< the frame's place in decode order
  int32_t backward = -1;    ///< display index of the reference before it (-1: none)
  int32_t forward = -1;     ///< display index of the reference after it (B-frames; -1: none)
  FrameType type = FrameType::Other;
  bool key = false;  ///< a frame decoding can start at
};

struct VideoIndex {
  static constexpr int kVersion = 1;

  // What the index is of: a changed file invalidates it.
  uint64_t fileSize = 0;
  int64_t fileTime = 0;  ///< modification time, seconds since the epoch

  Rational timeBase{1, 90000};  ///< of pts values
  FrameRate frameRate;          ///< nominal rate of the stream
  int width = 0, height = 0;
  std::string codec;
  int64_t startPts = 0;            ///< pts of frame 0 (a file may start at a non-zero time)
  bool byteSeekable = false;       ///< seeks by byte position work for this container
  std::vector<FrameEntry> frames;  ///< display order

  int64_t frameCount() const { return static_cast<int64_t>(frames.size()); }
  /// Time of frame n relative to frame 0, from its timestamp.
  Seconds timeOf(int64_t n) const;
  /// Time of frame 0 on the container's clock (seconds).
  Seconds startTime() const;
  /// Display index of the frame with this pts, or -1.
  int64_t findPts(int64_t pts) const;
  /// The last key frame at or before display index n whose pts is not after frame n's.
  int64_t keyFrameBefore(int64_t n) const;

  /// Writes the index (text, one frame a line, like the thesis's .map). Atomic. Throws IoError.
  void save(const std::filesystem::path& path) const;
  /// Reads an index; nullopt if it is missing, of another version, or unreadable.
  static std::optional<VideoIndex> load(const std::filesystem::path& path);
};

}  // namespace thead::core
