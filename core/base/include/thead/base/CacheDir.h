#pragma once
// The user's cache folder for what thead keeps between runs (video frame indices, the open cache).

#include <filesystem>

namespace thead::core {

/// $XDG_CACHE_HOME/thead, else $HOME/.cache/thead; empty when neither variable is set.
std::filesystem::path userCacheDir();

}  // namespace thead::core
