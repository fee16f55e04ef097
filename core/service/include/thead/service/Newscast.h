#pragma once
// The automated newscaster (thesis §3.6.1, Fig. 3.25-3.27): a news feed becomes a web site where
// the talent reads each item's headline and summary. Per item an MP4 (H.264 + AAC, index first)
// with WebVTT captions timed on the speech; the page index.html (the head on the left, the
// headlines on the right: click one to hear it, the next follows); the playlist as SMIL 3.0 (all
// items, and one per item from it to the end, as the thesis's Fig. 3.27) and as HLS (an M3U8 of
// the items' MPEG-TS). A rerun with a changed feed renders only the items it has not rendered.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "thead/base/Progress.h"
#include "thead/base/Time.h"
#include "thead/labels/LabelTimeline.h"
#include "thead/player/TalkingHead.h"
#include "thead/service/Feed.h"

namespace thead::core {

struct NewscastOptions {
  int maxItems = 20;            ///< the feed's first items read; the others are left out
  std::string voice = "kal16";  ///< TTS voice
  std::string renderer = "2.5d";
  int pauseMs = 500;           ///< silence between the headline and the summary, and at each end
  size_t maxItemChars = 1500;  ///< an item's text past this is cut at a sentence end
  int crf = 23;                ///< H.264 quality
  std::string title;           ///< the page's title; empty: the feed's
  bool isValid(std::string* why = nullptr) const;
};

/// One caption: a stretch of the speech and the words said in it, as the feed wrote them.
struct CaptionCue {
  Seconds begin{0.0}, end{0.0};
  std::string text;
};

/// Captions of a text from the times of its spoken words (the TTS's word tier, whose words are
/// normalized: "25" is "twenty five"): the text's own words, in cues of at most maxChars
/// characters, cut at sentence ends and pauses.
std::vector<CaptionCue> captionCues(std::string_view text, const Tier& spokenWords, size_t maxChars = 42);
/// The cues as a WebVTT file's text.
std::string webVtt(const std::vector<CaptionCue>& cues);

struct NewscastItemReport {
  std::string id;  ///< the file name stem under SITE/items/
  std::string title;
  double seconds = 0;     ///< the speech's length
  bool rendered = false;  ///< in this run (false: kept from an earlier run)
};

struct NewscastReport {
  std::vector<NewscastItemReport> items;  ///< on the page, in the feed's order
  int rendered = 0, kept = 0, removed = 0;
  /// Items that could not be rendered (the TTS refused the text, ...), each with why; the
  /// others are on the page.
  std::vector<std::string> failures;
  bool cancelled = false;
  std::string summary() const;
};

/// Makes or updates the site in `site` from the feed. Throws DataError for invalid options, IoError
/// when the site cannot be written; an item that fails is reported and left out. Cancelling stops
/// between items, the site as it was plus the items finished.
NewscastReport makeNewscast(const TalkingHead& head, const Feed& feed, const std::filesystem::path& site,
                            const NewscastOptions& options, ProgressSink& progress);

}  // namespace thead::core
