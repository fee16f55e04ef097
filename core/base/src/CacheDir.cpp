#include "thead/base/CacheDir.h"

#include <cstdlib>

namespace thead::core {

std::filesystem::path userCacheDir() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::filesystem::path(x) / "thead";
  if (const char* h = std::getenv("HOME"); h && *h) return std::filesystem::path(h) / ".cache" / "thead";
  return {};
}

}  // namespace thead::core
