// Fuzz target: masks.json. A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>

#include "FuzzSupport.h"
#include "thead/model/MaskContours.h"

using namespace thead;

THEAD_FUZZ_TARGET(mask_contours) {
  const auto path = fuzz::writeScratch("masks.json", fuzz::asText(data, size));
  fuzz::expectClean([&] { (void)core::readMaskContours(path); });
  return 0;
}
