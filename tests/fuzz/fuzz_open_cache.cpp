// Fuzz target: the open cache file (thead/player/OpenCache.h) that TalkingHead::open maps. The
// input is the file without its checksum, which the target appends, so that the fuzzer reaches
// the parsing behind it; the token asked for is the one the input names. Whatever read() accepts
// must be searchable: a few frames of unit selection run over it.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "FuzzSupport.h"
#include "thead/player/OpenCache.h"
#include "thead/synthesis/UnitSelection.h"

using namespace thead;

THEAD_FUZZ_TARGET(open_cache) {
  std::string file(reinterpret_cast<const char*>(data), size);
  const uint64_t sum = core::opencache::checksum(data, size);
  file.append(reinterpret_cast<const char*>(&sum), sizeof sum);
  int64_t token = 0;
  if (size >= 20) std::memcpy(&token, data + 12, sizeof token);  // after the magic and the format
  const auto path = fuzz::writeScratch("model.open", file);
  fuzz::expectClean([&] {
    const auto contents = core::opencache::read(path, token);
    if (!contents || contents->selection.size() == 0) return;
    std::vector<core::Phoneme> target;
    for (size_t e = 0; e < contents->selection.size() && target.size() < 8; ++e)
      target.push_back(static_cast<core::Phoneme>(contents->selection.phoneme[e] % core::kPhonemeCount));
    (void)core::selectUnits(contents->selection, target, core::SelectionOptions{});
  });
  return 0;
}
