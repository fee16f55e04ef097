// Fuzz target: a session's camera calibration.json. A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>

#include "FuzzSupport.h"
#include "thead/geometry/Camera.h"

using namespace thead;

THEAD_FUZZ_TARGET(calibration) {
  const auto path = fuzz::writeScratch("calibration.json", fuzz::asText(data, size));
  fuzz::expectClean([&] { (void)core::readCalibration(path); });
  return 0;
}
