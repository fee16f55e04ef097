#include "TestSupport.h"

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include "thead/base/Text.h"

namespace thead::test {

std::filesystem::path sharedData() {
  // THEAD_SHARED_DATA: another data folder, or "none" to run as if there were none (the
  // sanitizer builds, where rebuilding the GRID fixtures would take an hour).
  const char* env = std::getenv("THEAD_SHARED_DATA");
  if (env && std::string(env) == "none") return {};
  std::filesystem::path p = env && *env ? env : THEAD_SHARED_DATA_DIR;
  return std::filesystem::is_directory(p) ? p : std::filesystem::path();
}

std::filesystem::path sharedDataPath(const std::string& relative) {
  auto base = sharedData();
  if (base.empty()) return {};
  auto p = base / relative;
  return std::filesystem::exists(p) ? p : std::filesystem::path();
}

std::filesystem::path sourceDir() { return THEAD_SOURCE_DIR; }

TempDir::TempDir() {
  std::random_device rd;
  path_ =
      std::filesystem::temp_directory_path() / ("thead-test-" + std::to_string(getpid()) + "-" + std::to_string(rd()));
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

void writeBytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string readBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

CommandResult runCommand(const std::string& command) {
  CommandResult r;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  int status = pclose(pipe);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

const std::vector<std::string>& gridS1Spread() {
  static const std::vector<std::string> ids{"bbaf2n", "bgbn8n", "brwa3s", "lbakzn", "lgbs8p", "lrwf3a", "pbai7a",
                                            "pgbr2p", "priv4n", "pwwy4p", "sgbc7s", "sria9a", "swwj1a"};
  return ids;
}

std::filesystem::path cachedFixture(const std::string& name,
                                    const std::function<void(const std::filesystem::path&)>& make) {
  namespace fs = std::filesystem;
  const fs::path cache = fs::path(THEAD_BINARY_DIR) / "test-cache" / name;
  fs::create_directories(cache.parent_path());
  const int lock = ::open((cache.string() + ".lock").c_str(), O_CREAT | O_RDWR, 0644);
  if (lock >= 0) ::flock(lock, LOCK_EX);
  try {
    if (!fs::exists(cache / "done")) {
      const fs::path work = cache.string() + ".partial";
      fs::remove_all(work);
      fs::create_directories(work);
      make(work);
      core::writeTextFile(work / "done", "ok\n");
      fs::remove_all(cache);
      fs::rename(work, cache);
    }
  } catch (...) {
    if (lock >= 0) ::flock(lock, LOCK_UN), ::close(lock);
    throw;
  }
  if (lock >= 0) ::flock(lock, LOCK_UN), ::close(lock);
  return cache;
}

}  // namespace thead::test
