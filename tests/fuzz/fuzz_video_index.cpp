// Fuzz target: the video index (.thmap). A bad input must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>

#include "FuzzSupport.h"
#include "thead/media/VideoIndex.h"

using namespace thead;

THEAD_FUZZ_TARGET(video_index) {
  const auto path = fuzz::writeScratch("video.mp4.thmap", fuzz::asText(data, size));
  fuzz::expectClean([&] { (void)core::VideoIndex::load(path); });
  return 0;
}
