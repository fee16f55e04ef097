// Fuzz target: the viseme hierarchy file. A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>

#include "FuzzSupport.h"
#include "thead/phonetics/VisemeHierarchy.h"

using namespace thead;

THEAD_FUZZ_TARGET(visemes) {
  fuzz::expectClean([&] { (void)core::VisemeHierarchy::parse(fuzz::asText(data, size), "fuzz-visemes.txt"); });
  return 0;
}
