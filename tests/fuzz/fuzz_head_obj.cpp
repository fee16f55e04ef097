// Fuzz target: a head model part (OBJ). A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "FuzzSupport.h"
#include "thead/mesh/HeadModelIo.h"

using namespace thead;

THEAD_FUZZ_TARGET(head_obj) {
  // The generic head's model.json and parts, its mouth part from the input.
  static const bool copied = [] {
    std::filesystem::create_directories(fuzz::scratch() / "head");
    for (const auto& e : std::filesystem::directory_iterator(THEAD_FUZZ_GENERIC_HEAD))
      std::filesystem::copy_file(e.path(), fuzz::scratch() / "head" / e.path().filename(),
                                 std::filesystem::copy_options::overwrite_existing);
    return true;
  }();
  (void)copied;
  fuzz::writeScratch("head/mouth.obj", fuzz::asText(data, size));
  fuzz::expectClean([&] { (void)mesh::readHeadModel(fuzz::scratch() / "head"); });
  return 0;
}
