// Fuzz target: the head model's model.json. A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "FuzzSupport.h"
#include "thead/mesh/HeadModelIo.h"

using namespace thead;

THEAD_FUZZ_TARGET(head_model) {
  // model.json from the input, the parts the generic head's own OBJ files.
  static const bool copied = (fuzz::copyIntoScratch(THEAD_FUZZ_GENERIC_HEAD, "head", ".obj"), true);
  (void)copied;
  fuzz::writeScratch("head/model.json", fuzz::asText(data, size));
  fuzz::expectClean([&] { (void)mesh::readHeadModel(fuzz::scratch() / "head"); });
  return 0;
}
