// Fuzz target: a model's closure-review.json (the closures a technician rejected in the closure
// corrector). A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>

#include "FuzzSupport.h"
#include "thead/database/ClosureReview.h"

using namespace thead;

THEAD_FUZZ_TARGET(closure_review) {
  fuzz::writeScratch("model/closure-review.json", fuzz::asText(data, size));
  fuzz::expectClean([&] {
    const auto rejected = core::readClosureRejections(fuzz::scratch() / "model");
    core::writeClosureRejections(fuzz::scratch() / "again", rejected);  // and what it read is written back
  });
  return 0;
}
