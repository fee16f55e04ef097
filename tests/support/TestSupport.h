#pragma once
// Helpers shared by the tests: where the real data and the sources are, temporary folders,
// and skipping with a message when real data is absent.

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace thead::test {

/// ../shared/data beside the project (empty path if absent).
std::filesystem::path sharedData();
/// A file or folder under ../shared/data, or empty if that is absent.
std::filesystem::path sharedDataPath(const std::string& relative);
std::filesystem::path sourceDir();

/// A fresh empty folder, removed when the object goes.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

/// A fixture built once per build folder, under build/test-cache/NAME: the first test process
/// to ask builds it (make(folder) fills a fresh folder, renamed into place when done) under a
/// lock, the others wait and open it. Returns the folder.
std::filesystem::path cachedFixture(const std::string& name,
                                    const std::function<void(const std::filesystem::path&)>& make);

/// Thirteen GRID s1 sentences spread over the speaker's 400 (every 33rd), for tests on real video.
const std::vector<std::string>& gridS1Spread();

/// Writes bytes to a file (for building malformed inputs).
void writeBytes(const std::filesystem::path& path, const std::string& bytes);
std::string readBytes(const std::filesystem::path& path);

/// Runs a shell command, returning its exit status and what it printed on stdout+stderr.
struct CommandResult {
  int status = -1;
  std::string output;
};
CommandResult runCommand(const std::string& command);

}  // namespace thead::test

/// Skips the test with a message when a path under ../shared/data is missing.
#define THEAD_REQUIRE_SHARED_DATA(var, relative)      \
  auto var = ::thead::test::sharedDataPath(relative); \
  if (var.empty()) GTEST_SKIP() << "real data ../shared/data/" << (relative) << " is absent"
