// Fuzz target: the TTS markup of a text. A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>

#include "FuzzSupport.h"
#include "thead/speech/Markup.h"

using namespace thead;

THEAD_FUZZ_TARGET(markup) {
  fuzz::expectClean([&] { (void)core::parseMarkup(fuzz::asText(data, size)); });
  return 0;
}
