// Fuzz target: every label format: thesis phoneme file, TextGrid long and short (UTF-8, UTF-16), Audacity, GRID .align,
// TIMIT .phn/.wrd. A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>

#include "FuzzSupport.h"
#include "thead/labels/LabelFormat.h"

using namespace thead;

THEAD_FUZZ_TARGET(labels) {
  // The first byte picks the file's extension (detection goes by content and extension); the
  // rest is the file, read as a user's file is (UTF-16 and BOMs decoded).
  static const char* kExt[] = {".TextGrid", ".txt", ".lab", ".align", ".phn", ".wrd", ".phoneme", ""};
  if (size == 0) return 0;
  const auto path = fuzz::writeScratch(std::string("labels") + kExt[data[0] % 8], fuzz::asText(data + 1, size - 1));
  fuzz::expectClean([&] {
    const core::LabelTimeline t = core::readLabels(path);
    for (const auto f : {core::LabelFormat::TextGridLong, core::LabelFormat::Thesis, core::LabelFormat::Audacity})
      fuzz::expectClean([&] { (void)core::formatLabels(t, f); });
  });
  return 0;
}
