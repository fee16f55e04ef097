// Fuzz target: the newscaster's feed reader (RSS 2.0 and Atom through libxml2), and the captions
// of what it read. A bad feed must be refused with a core::Error (FuzzSupport.h).
#include <cstddef>
#include <cstdint>

#include "FuzzSupport.h"
#include "thead/base/Text.h"
#include "thead/service/Newscast.h"

using namespace thead;

THEAD_FUZZ_TARGET(feed) {
  fuzz::expectClean([&] {
    const core::Feed f = core::parseFeed(fuzz::asText(data, size), "feed.xml");
    // Captions of each item timed on a made-up word tier: one word a 0.3 s.
    for (const auto& item : f.items) {
      core::Tier words = core::Tier::intervalTier("words");
      double t = 0;
      for (auto w : core::splitWhitespace(item.summary)) {
        words.intervals.push_back({core::TimeRange{core::Seconds(t), core::Seconds(t + 0.3)}, std::string(w)});
        t += 0.3;
      }
      core::webVtt(core::captionCues(item.title + " " + item.summary, words));
    }
  });
  return 0;
}
