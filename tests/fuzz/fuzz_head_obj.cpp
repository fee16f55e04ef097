// Fuzz target: a head model part (OBJ). A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "FuzzSupport.h"
#include "thead/mesh/HeadModelIo.h"

using namespace thead;

THEAD_FUZZ_TARGET(head_obj) {
  // The generic head's model.json and parts, its mouth part from the input.
  static const bool copied = (fuzz::copyIntoScratch(THEAD_FUZZ_GENERIC_HEAD, "head"), true);
  (void)copied;
  fuzz::writeScratch("head/mouth.obj", fuzz::asText(data, size));
  fuzz::expectClean([&] { (void)mesh::readHeadModel(fuzz::scratch() / "head"); });
  return 0;
}
