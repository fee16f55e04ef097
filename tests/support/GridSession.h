#pragma once
// Tests on real video: a session of the thirteen GRID s1 sentences of gridS1Spread(), imported
// from ../shared/data/grid/s1 (links thead::session).
#include <filesystem>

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

}  // namespace thead::test
