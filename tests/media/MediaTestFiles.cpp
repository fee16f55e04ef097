#include "MediaTestFiles.h"

#include <unistd.h>

#include "TestSupport.h"

namespace thead::test {

bool haveFfmpeg() { return runCommand("command -v ffmpeg && command -v ffprobe").status == 0; }

std::filesystem::path generatedDir() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("thead-media-" + std::to_string(getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

namespace {
struct Cleanup {
  ~Cleanup() {
    std::error_code ec;
    std::filesystem::remove_all(generatedDir(), ec);
  }
};
}  // namespace

const std::vector<GeneratedVideo>& generatedVideos() {
  generatedDir();  // constructed before the cleanup, so it is still alive when the cleanup runs
  static Cleanup cleanup;
  static const std::vector<GeneratedVideo> videos = [] {
    std::vector<GeneratedVideo> v;
    if (!haveFfmpeg()) return v;
    struct Spec {
      const char* name;
      const char* file;
      const char* args;
    } specs[] = {
        {"mpeg1-ps", "mpeg1.mpg", "-c:v mpeg1video -g 12 -bf 2 -q:v 4 -c:a mp2 -ar 44100"},
        {"mpeg2-ps", "mpeg2.mpg", "-c:v mpeg2video -g 12 -bf 2 -q:v 4 -c:a mp2 -f vob"},
        {"mpeg2-ts-offset", "mpeg2.ts", "-c:v mpeg2video -g 12 -bf 2 -q:v 4 -c:a mp2 -output_ts_offset 10 -f mpegts"},
        {"h264-mp4", "h264.mp4", "-c:v libx264 -preset ultrafast -g 12 -bf 2 -c:a aac"},
        {"h264-mkv", "h264.mkv", "-c:v libx264 -preset veryfast -g 12 -bf 3 -c:a aac"},
        {"mpeg4-avi", "mpeg4.avi", "-c:v mpeg4 -g 12 -bf 2 -q:v 4 -c:a mp2"},
    };
    const int frames = 60;
    for (const auto& s : specs) {
      auto path = generatedDir() / s.file;
      std::string cmd =
          "ffmpeg -v error -y -f lavfi -t 2.4 -i testsrc=size=320x240:rate=25 -f lavfi -t 2.4 -i "
          "sine=frequency=440:sample_rate=44100 " +
          std::string(s.args) + " '" + path.string() + "'";
      if (runCommand(cmd).status == 0) v.push_back({s.name, path, frames});
    }
    auto seq = generatedDir() / "seq";
    std::filesystem::create_directories(seq);
    if (runCommand("ffmpeg -v error -y -f lavfi -i testsrc=size=160x120:rate=25 -frames:v 20 '" +
                   (seq / "f%04d.png").string() + "'")
            .status == 0)
      v.push_back({"png-sequence", seq, 20});
    return v;
  }();
  return videos;
}

}  // namespace thead::test
