// Fuzz target: a motion library (visual prosody). A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>

#include "FuzzSupport.h"
#include "thead/player/VisualProsody.h"

using namespace thead;

THEAD_FUZZ_TARGET(motion_library) {
  const auto path = fuzz::writeScratch("motion.json", fuzz::asText(data, size));
  fuzz::expectClean([&] { (void)core::MotionLibrary::read(path); });
  return 0;
}
