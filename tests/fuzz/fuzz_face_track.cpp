// Fuzz target: an analysis CSV (analysis/ID.csv). A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>

#include "FuzzSupport.h"
#include "thead/analysis/FaceTrack.h"

using namespace thead;

THEAD_FUZZ_TARGET(face_track) {
  const auto path = fuzz::writeScratch("track.csv", fuzz::asText(data, size));
  fuzz::expectClean([&] { (void)core::readFaceTrackCsv(path); });
  return 0;
}
