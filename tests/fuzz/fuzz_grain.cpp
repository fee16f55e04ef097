// Fuzz target: a model's grain.json. A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>

#include "FuzzSupport.h"
#include "thead/player/Grain.h"

using namespace thead;

THEAD_FUZZ_TARGET(grain) {
  fuzz::writeScratch("model/grain.json", fuzz::asText(data, size));
  fuzz::expectClean([&] { (void)core::readGrain(fuzz::scratch() / "model"); });
  return 0;
}
