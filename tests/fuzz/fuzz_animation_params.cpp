// Fuzz target: the help-desk client's reader of a server's animation parameters (HelpDesk.h), its
// Opus audio included. A bad reply must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>

#include "FuzzSupport.h"
#include "thead/service/HelpDesk.h"

using namespace thead;

THEAD_FUZZ_TARGET(animation_params) {
  fuzz::expectClean([&] { core::parseAnimationParams(fuzz::asText(data, size)); });
  return 0;
}
