// Fuzz target: the unit-selection settings file. A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>

#include "FuzzSupport.h"
#include "thead/synthesis/SearchSettings.h"

using namespace thead;

THEAD_FUZZ_TARGET(search_settings) {
  const auto path = fuzz::writeScratch("search.json", fuzz::asText(data, size));
  fuzz::expectClean([&] {
    core::SearchSettings s;
    core::readSearchSettings(path, s);
  });
  return 0;
}
