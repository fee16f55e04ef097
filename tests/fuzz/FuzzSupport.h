#pragma once
// What every fuzz target shares: a scratch folder for readers that take a path, and the rule of
// the suite: a reader may refuse its input only with one of the project's errors (core::Error,
// which names the file and the place); any other exception escaping it is a finding (abort), as
// are the crashes, leaks and undefined behaviour the sanitizers report.

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <string_view>
#include <typeinfo>

#include <signal.h>
#include <unistd.h>

#include "thead/base/Error.h"

namespace thead::fuzz {

/// A target's entry: the bytes of one input; returns 0.
using Target = int (*)(const uint8_t* data, size_t size);
/// Replay builds (the normal test suite) register each target under its name; returns 0.
int registerTarget(const char* name, Target target);

/// A folder of this process under $TMPDIR (default /tmp), made once, removed at exit. The
/// folders of earlier runs whose process is gone (a crash, a timeout: libFuzzer leaves those
/// without running exit handlers) are removed when the first one is made.
inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    const char* t = std::getenv("TMPDIR");
    const std::filesystem::path root(t && *t ? t : "/tmp");
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(root, ec)) {
      const std::string name = e.path().filename().string();
      if (name.rfind("thead-fuzz-", 0) != 0) continue;
      char* end = nullptr;
      const long pid = std::strtol(name.c_str() + 11, &end, 10);
      if (pid > 0 && *end == '\0' && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH)
        std::filesystem::remove_all(e.path(), ec);
    }
    std::filesystem::path d = root / ("thead-fuzz-" + std::to_string(static_cast<long long>(::getpid())));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(scratch(), ec);
    });
    return d;
  }();
  return dir;
}

/// Writes the bytes to scratch()/name (replacing it) and returns the path.
inline std::filesystem::path writeScratch(const std::string& name, std::string_view bytes) {
  const std::filesystem::path p = scratch() / name;
  std::filesystem::create_directories(p.parent_path());
  FILE* f = std::fopen(p.c_str(), "wb");
  if (!f) std::abort();
  if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size()) std::abort();
  std::fclose(f);
  return p;
}

/// Copies the files of `from` (those ending in `ext`, or all) into scratch()/`to` (overwritten).
inline void copyIntoScratch(const std::filesystem::path& from, const std::string& to, const std::string& ext = {}) {
  std::filesystem::create_directories(scratch() / to);
  for (const auto& e : std::filesystem::directory_iterator(from))
    if (ext.empty() || e.path().extension() == ext)
      std::filesystem::copy_file(e.path(), scratch() / to / e.path().filename(),
                                 std::filesystem::copy_options::overwrite_existing);
}

inline std::string_view asText(const uint8_t* data, size_t size) { return {reinterpret_cast<const char*>(data), size}; }

/// Runs f: returns normally or refuses with core::Error; anything else aborts with its message.
template <class F>
void expectClean(F&& f) {
  try {
    f();
  } catch (const core::Error&) {
    // a clear refusal: what a reader should do with bad input
  } catch (const std::exception& e) {
    std::fprintf(stderr, "finding: a %s escaped the reader: %s\n", typeid(e).name(), e.what());
    std::abort();
  }
}

}  // namespace thead::fuzz

/// Defines the target NAME: LLVMFuzzerTestOneInput in a fuzz build; in the replay build
/// (THEAD_FUZZ_REPLAY, tests/fuzz/ReplayTest.cpp) a function registered under NAME, so that every
/// seed and every input that once made a finding runs in the normal test suite.
#ifdef THEAD_FUZZ_REPLAY
#define THEAD_FUZZ_TARGET(name)                                  \
  static int theadFuzz_##name(const uint8_t* data, size_t size); \
  [[maybe_unused]] static const int theadFuzzRegistered_##name = \
      ::thead::fuzz::registerTarget(#name, theadFuzz_##name);    \
  static int theadFuzz_##name(const uint8_t* data, size_t size)
#else
#define THEAD_FUZZ_TARGET(name) extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
#endif
