#include "ConsoleProgress.h"

#include <algorithm>
#include <cstdio>
#include <mutex>

#include <unistd.h>

namespace thead::app {

void printBatchFailure(const core::BatchFailure& f) {
  static std::mutex m;
  std::lock_guard<std::mutex> lock(m);
  std::fprintf(stderr, "\r\033[Kfailed: %s: %s\n", f.id.c_str(), f.message.c_str());
}

ConsoleProgress::ConsoleProgress() : enabled_(isatty(STDERR_FILENO) != 0) {}

ConsoleProgress::~ConsoleProgress() {
  if (drawn_) std::fprintf(stderr, "\r\033[K");
}

void ConsoleProgress::report(double fraction, std::string_view stage) {
  if (!enabled_) return;
  auto now = std::chrono::steady_clock::now();
  if (fraction < 1.0 && now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  int filled = static_cast<int>(fraction * 30);
  std::string bar(static_cast<size_t>(std::clamp(filled, 0, 30)), '#');
  bar.resize(30, '.');
  std::fprintf(stderr, "\r\033[K[%s] %3d%% %.*s", bar.c_str(), static_cast<int>(fraction * 100),
               static_cast<int>(stage.size()), stage.data());
  std::fflush(stderr);
  drawn_ = true;
}

}  // namespace thead::app
