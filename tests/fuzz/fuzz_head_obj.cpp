// Fuzz target: a head model part (OBJ): read by the part's own reader, and where that takes it,
// as the generic head's mouth by readHeadModel (matched against the part's description). Most
// inputs stop at the first reader, which is why this target runs at hundreds of inputs a second
// rather than the forty of reading all seven parts each time. A bad input must be refused with a
// core::Error (FuzzSupport.h).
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
  const std::filesystem::path obj = fuzz::writeScratch("head/mouth.obj", fuzz::asText(data, size));
  fuzz::expectClean([&] {
    core::HeadPart part;
    mesh::readPartMesh(part, obj);
    (void)mesh::readHeadModel(fuzz::scratch() / "head");
  });
  return 0;
}
