#include "thead/media/VideoReader.h"

#include <cstdlib>
#include <functional>

#include <unistd.h>

#include "Readers.h"
#include "thead/base/CacheDir.h"
#include "thead/base/Error.h"

namespace thead::core {

bool VideoReaderOptions::isValid(std::string* why) const {
  if (!sequenceRate.fps.valid()) {
    if (why) *why = "sequenceRate must be a positive frame rate";
    return false;
  }
  return true;
}

std::filesystem::path indexPathFor(const std::filesystem::path& video, const VideoReaderOptions& options) {
  std::filesystem::path abs = std::filesystem::absolute(video);
  std::string name = abs.filename().string() + ".thmap";
  if (!options.indexDir.empty()) return options.indexDir / name;
  std::filesystem::path dir = abs.parent_path();
  if (access(dir.c_str(), W_OK) == 0) return dir / name;
  std::filesystem::path cache = userCacheDir();
  if (cache.empty()) cache = std::filesystem::temp_directory_path() / "thead";
  // Several folders may hold files of the same name: key by the full path.
  size_t hash = std::hash<std::string>{}(abs.string());
  return cache / "index" / (std::to_string(hash) + "-" + name);
}

std::unique_ptr<VideoReader> VideoReader::open(const std::filesystem::path& path, const VideoReaderOptions& options) {
  std::string why;
  THEAD_ASSERT(options.isValid(&why), why.c_str());
  if (detail::isImageSequence(path)) return detail::openImageSequence(path, options);
  return detail::openFfmpegVideo(path, options);
}

}  // namespace thead::core
