// Fuzz target: the body of `thead serve`'s POST /v1/synth. A bad request must be refused with a
// RequestError (a core::Error: its status, code and message go back to the client).
#include <cstddef>
#include <cstdint>

#include "FuzzSupport.h"
#include "thead/service/SynthService.h"

using namespace thead;

THEAD_FUZZ_TARGET(synth_request) {
  core::ServiceOptions options;
  options.maxTextChars = 200;
  fuzz::expectClean([&] { core::parseSynthRequest(fuzz::asText(data, size), options); });
  return 0;
}
