// Fuzz target: the aligner's boundary model file. A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>

#include "FuzzSupport.h"
#include "thead/speech/BoundaryModel.h"

using namespace thead;

THEAD_FUZZ_TARGET(boundary_model) {
  fuzz::expectClean([&] { (void)core::BoundaryModel::parse(fuzz::asText(data, size), "fuzz-boundary.txt"); });
  return 0;
}
