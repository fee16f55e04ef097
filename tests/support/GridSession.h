#pragma once
// Tests on real video: a session of the thirteen GRID s1 sentences of gridS1Spread(), imported
// from ../shared/data/grid/s1, or of one of GRID's other speakers (links thead::session).
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "TestSupport.h"
#include "thead/base/Progress.h"
#include "thead/session/Import.h"
#include "thead/session/Session.h"

namespace thead::test {

inline core::Session importGridSpread(const std::filesystem::path& grid, const std::filesystem::path& sessionDir) {
  core::ImportOptions io;
  io.layout = core::ImportLayout::Grid;
  io.batch.only = gridS1Spread();
  core::NullProgress np;
  core::importRecordings(grid, sessionDir, io, np);
  return core::Session::open(sessionDir);
}

/// A session of the GRID s1 sentences `ids` of `grid`, imported into sessionDir.
inline core::Session importGridSentences(const std::filesystem::path& grid, const std::filesystem::path& sessionDir,
                                         std::vector<std::string> ids) {
  core::ImportOptions io;
  io.layout = core::ImportLayout::Grid;
  io.batch.only = std::move(ids);
  core::NullProgress np;
  core::importRecordings(grid, sessionDir, io, np);
  return core::Session::open(sessionDir);
}

/// A session of one clip of ../shared/data/grid/other-speakers (`id`, e.g. "lrwp9a"): the clip
/// linked into dir/src with a placeholder transcript, imported into dir/s.
inline core::Session importOtherSpeaker(const std::filesystem::path& others, const std::filesystem::path& dir,
                                        const std::string& id) {
  std::filesystem::create_directories(dir / "src");
  std::filesystem::create_symlink(others / (id + ".mpg"), dir / "src" / (id + ".mpg"));
  writeBytes(dir / "src" / (id + ".txt"), "a GRID sentence\n");
  core::NullProgress np;
  core::importRecordings(dir / "src", dir / "s", core::ImportOptions{}, np);
  return core::Session::open(dir / "s");
}

}  // namespace thead::test
