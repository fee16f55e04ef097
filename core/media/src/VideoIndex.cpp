#include "thead/media/VideoIndex.h"

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "thead/base/Text.h"

namespace thead::core {

Seconds VideoIndex::timeOf(int64_t n) const {
  return Seconds(static_cast<double>(frames.at(static_cast<size_t>(n)).pts - startPts) * timeBase.toDouble());
}

Seconds VideoIndex::startTime() const { return Seconds(static_cast<double>(startPts) * timeBase.toDouble()); }

int64_t VideoIndex::findPts(int64_t pts) const {
  auto it =
      std::lower_bound(frames.begin(), frames.end(), pts, [](const FrameEntry& e, int64_t v) { return e.pts < v; });
  return it != frames.end() && it->pts == pts ? it - frames.begin() : -1;
}

int64_t VideoIndex::keyFrameBefore(int64_t n) const {
  for (int64_t k = n; k >= 0; --k)
    if (frames[static_cast<size_t>(k)].key) return k;
  return 0;
}

void VideoIndex::save(const std::filesystem::path& path) const {
  std::string o;
  char buf[256];
  std::snprintf(buf, sizeof buf, "thead-video-index %d\n", kVersion);
  o += buf;
  std::snprintf(buf, sizeof buf, "file %" PRIu64 " %" PRId64 "\n", fileSize, fileTime);
  o += buf;
  std::snprintf(buf, sizeof buf,
                "stream %s %dx%d rate %" PRId64 "/%" PRId64 " timebase %" PRId64 "/%" PRId64 " start %" PRId64
                " byteseek %d frames %zu\n",
                codec.empty() ? "unknown" : codec.c_str(), width, height, frameRate.fps.num, frameRate.fps.den,
                timeBase.num, timeBase.den, startPts, byteSeekable ? 1 : 0, frames.size());
  o += buf;
  for (size_t i = 0; i < frames.size(); ++i) {
    const auto& f = frames[i];
    std::snprintf(buf, sizeof buf, "Fr=%zu Type=%c D=%d Bk=%d Fw=%d K=%d pts=%" PRId64 " f=0x%016" PRIx64 "\n", i,
                  static_cast<char>(f.type), f.decodeIndex, f.backward, f.forward, f.key ? 1 : 0, f.pts,
                  static_cast<uint64_t>(f.position));
    o += buf;
  }
  writeTextFile(path, o);
}

namespace {
constexpr size_t kMinFrameLineBytes = 40;  // "Fr=0 Type=I D=0 Bk=0 Fw=0 K=1 pts=0 f=0x0\n" is 42
}  // namespace

std::optional<VideoIndex> VideoIndex::load(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return std::nullopt;
  std::string line;
  VideoIndex idx;
  int version = 0;
  if (!std::getline(in, line) || std::sscanf(line.c_str(), "thead-video-index %d", &version) != 1 ||
      version != kVersion)
    return std::nullopt;
  if (!std::getline(in, line) ||
      std::sscanf(line.c_str(), "file %" SCNu64 " %" SCNd64, &idx.fileSize, &idx.fileTime) != 2)
    return std::nullopt;
  char codec[64] = {0};
  int bs = 0;
  size_t count = 0;
  if (!std::getline(in, line) ||
      std::sscanf(line.c_str(),
                  "stream %63s %dx%d rate %" SCNd64 "/%" SCNd64 " timebase %" SCNd64 "/%" SCNd64 " start %" SCNd64
                  " byteseek %d frames %zu",
                  codec, &idx.width, &idx.height, &idx.frameRate.fps.num, &idx.frameRate.fps.den, &idx.timeBase.num,
                  &idx.timeBase.den, &idx.startPts, &bs, &count) != 10)
    return std::nullopt;
  idx.codec = codec;
  idx.byteSeekable = bs != 0;
  // A frame is a line of some 50 bytes: a count the file cannot hold is a damaged index (rebuilt),
  // not memory to reserve.
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  if (ec || count > bytes / kMinFrameLineBytes) return std::nullopt;
  idx.frames.reserve(count);
  while (std::getline(in, line)) {
    FrameEntry f;
    size_t n;
    char type;
    int key;
    uint64_t pos;
    if (std::sscanf(line.c_str(), "Fr=%zu Type=%c D=%d Bk=%d Fw=%d K=%d pts=%" SCNd64 " f=0x%" SCNx64, &n, &type,
                    &f.decodeIndex, &f.backward, &f.forward, &key, &f.pts, &pos) != 8 ||
        n != idx.frames.size())
      return std::nullopt;
    f.type = static_cast<FrameType>(type);
    f.key = key != 0;
    f.position = static_cast<int64_t>(pos);
    idx.frames.push_back(f);
  }
  if (idx.frames.size() != count) return std::nullopt;
  return idx;
}

}  // namespace thead::core
