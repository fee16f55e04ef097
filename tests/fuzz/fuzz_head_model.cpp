// Fuzz target: the head model's model.json. A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "FuzzSupport.h"
#include "thead/mesh/HeadModelIo.h"

using namespace thead;

THEAD_FUZZ_TARGET(head_model) {
  // model.json from the input, the parts the generic head's own OBJ files.
  static const bool copied = [] {
    std::filesystem::create_directories(fuzz::scratch() / "head");
    for (const auto& e : std::filesystem::directory_iterator(THEAD_FUZZ_GENERIC_HEAD))
      if (e.path().extension() == ".obj")
        std::filesystem::copy_file(e.path(), fuzz::scratch() / "head" / e.path().filename(),
                                   std::filesystem::copy_options::overwrite_existing);
    return true;
  }();
  (void)copied;
  fuzz::writeScratch("head/model.json", fuzz::asText(data, size));
  fuzz::expectClean([&] { (void)mesh::readHeadModel(fuzz::scratch() / "head"); });
  return 0;
}
