#pragma once
// Frame-exact random access to video: frame N of a file is the N-th frame in display order,
// the same pixels a sequential decode gives, whatever was read before. Works for MPEG-1/2
// (program and transport streams, B-frames), MPEG-4 and H.264 in MP4/MKV/AVI, and image
// sequences (a folder of images, or a printf pattern such as "frames/%05d.png").

#include <filesystem>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "thead/media/Rational.h"
#include "thead/media/VideoIndex.h"

namespace thead::core {

/// The largest frame a video may have, pixels a side (8K). A talking-head recording needs no
/// more; a file whose frames are larger is refused before a frame is decoded. Default 8192.
inline constexpr int kMaxVideoSide = 8192;

struct VideoReaderOptions {
  /// Where indexes are kept. Empty: beside the video ("NAME.ext.thmap") when that folder is
  /// writable, else $XDG_CACHE_HOME/thead/index (or ~/.cache/thead/index).
  std::filesystem::path indexDir;
  bool cacheIndex = true;           ///< load a saved index and save a new one
  FrameRate sequenceRate{{25, 1}};  ///< frame rate given to image sequences

  bool isValid(std::string* why = nullptr) const;
};

/// What a video holds.
struct VideoInfo {
  std::filesystem::path path;
  std::string codec;          ///< "mpeg1video", "h264", "png" (image sequences)
  int width = 0, height = 0;  ///< pixels
  FrameRate rate;             ///< nominal frame rate
  int64_t frameCount = 0;     ///< decodable frames
  Seconds duration{0.0};      ///< frameCount / rate
  Seconds startTime{0.0};     ///< time of frame 0 on the container's clock
  bool hasAudio = false;
  bool indexFromCache = false;  ///< the index was loaded, not built
  int64_t damagedPackets = 0;   ///< packets the decoder rejected while indexing
};

class VideoReader {
 public:
  virtual ~VideoReader() = default;

  /// Opens a video file, a folder of images, or an image pattern. Builds (or loads) the index.
  /// Throws IoError if it doesn't exist, DataError if it holds no decodable video or its frames
  /// are larger than kMaxVideoSide.
  static std::unique_ptr<VideoReader> open(const std::filesystem::path& path, const VideoReaderOptions& options = {});

  virtual const VideoInfo& info() const = 0;
  int64_t frameCount() const { return info().frameCount; }
  /// Frame n (0-based, display order) as 8-bit BGR. Throws DataError with the frame number
  /// when n is out of range or the frame cannot be decoded.
  virtual cv::Mat frame(int64_t n) = 0;
  /// The index (nullptr for image sequences).
  virtual const VideoIndex* index() const { return nullptr; }
  /// Where the index was loaded from or saved to (empty if not cached).
  virtual std::filesystem::path indexPath() const { return {}; }
};

/// The index file used for a video under these options.
std::filesystem::path indexPathFor(const std::filesystem::path& video, const VideoReaderOptions& options);

}  // namespace thead::core
