#pragma once
// Test videos made with the ffmpeg program (testsrc pattern, GOP 12, B-frames where the codec
// has them, a sine tone as sound), once per test run, in a temporary folder.
#include <filesystem>
#include <string>
#include <vector>

namespace thead::test {

struct GeneratedVideo {
  std::string name;  ///< e.g. "mpeg1-ps"
  std::filesystem::path path;
  int frames = 0;  ///< frames ffmpeg was asked for
};

/// Makes (once) and returns the generated test videos. Empty if ffmpeg is missing.
const std::vector<GeneratedVideo>& generatedVideos();
/// The folder they are in.
std::filesystem::path generatedDir();
bool haveFfmpeg();

}  // namespace thead::test
