// Image sequences: a folder of images (sorted by name) or a printf pattern ("f%04d.png").
#include <algorithm>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>

#include "Readers.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"

namespace thead::core::detail {
namespace {

bool isImageFile(const std::filesystem::path& p) {
  std::string e = toLowerAscii(p.extension().string());
  return e == ".png" || e == ".jpg" || e == ".jpeg" || e == ".bmp" || e == ".tif" || e == ".tiff" || e == ".ppm";
}

class ImageSequenceReader final : public VideoReader {
 public:
  ImageSequenceReader(std::vector<std::filesystem::path> files, const std::filesystem::path& source, FrameRate rate)
      : files_(std::move(files)) {
    info_.path = source;
    info_.codec = toLowerAscii(files_.front().extension().string().substr(1));
    info_.rate = rate;
    info_.frameCount = static_cast<int64_t>(files_.size());
    info_.duration = rate.timeOf(info_.frameCount);
    cv::Mat first = frame(0);
    info_.width = first.cols;
    info_.height = first.rows;
  }
  const VideoInfo& info() const override { return info_; }
  cv::Mat frame(int64_t n) override {
    if (n < 0 || n >= info_.frameCount)
      throw DataError("frame " + std::to_string(n) + " is out of range: the sequence has " +
                          std::to_string(info_.frameCount) + " frames",
                      ErrorContext{info_.path, {}, n});
    const auto& f = files_[static_cast<size_t>(n)];
    cv::Mat img = cv::imread(f.string(), cv::IMREAD_COLOR);
    if (img.empty()) throw DataError("cannot read image", ErrorContext{f, {}, n});
    if (info_.width && (img.cols != info_.width || img.rows != info_.height))
      throw DataError("image size differs from the first frame's", ErrorContext{f, {}, n});
    return img;
  }

 private:
  std::vector<std::filesystem::path> files_;
  VideoInfo info_;
};

}  // namespace

bool isImageSequence(const std::filesystem::path& path) {
  if (std::filesystem::is_directory(path)) return true;
  return path.filename().string().find('%') != std::string::npos && isImageFile(path);
}

std::unique_ptr<VideoReader> openImageSequence(const std::filesystem::path& path, const VideoReaderOptions& options) {
  std::vector<std::filesystem::path> files;
  if (std::filesystem::is_directory(path)) {
    for (const auto& e : std::filesystem::directory_iterator(path))
      if (e.is_regular_file() && isImageFile(e.path())) files.push_back(e.path());
    std::sort(files.begin(), files.end());
  } else {
    std::string pattern = path.string();
    for (int i = 0;; ++i) {
      char buf[4096];
      std::snprintf(buf, sizeof buf, pattern.c_str(), i);
      if (!std::filesystem::exists(buf)) {
        if (i == 0) continue;  // sequences may start at 0 or 1
        break;
      }
      files.emplace_back(buf);
    }
  }
  if (files.empty()) throw DataError("no images found for this image sequence", ErrorContext::inFile(path));
  return std::make_unique<ImageSequenceReader>(std::move(files), path, options.sequenceRate);
}

}  // namespace thead::core::detail
