// Fuzz target: session.json. A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>

#include "FuzzSupport.h"
#include "thead/session/Session.h"

using namespace thead;

THEAD_FUZZ_TARGET(session) {
  fuzz::writeScratch("session/session.json", fuzz::asText(data, size));
  fuzz::expectClean([&] { (void)core::Session::open(fuzz::scratch() / "session"); });
  return 0;
}
