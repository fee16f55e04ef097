#pragma once
// News feeds for the automated newscaster (thesis §3.6.1): RSS 2.0 and Atom 1.0 read into
// headlines and summaries as plain text (markup stripped, entities decoded), read with libxml2
// without network access or external entities, and bounded in size.

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace thead::core {

struct FeedItem {
  std::string id;         ///< the item's guid / Atom id, else its link, else its title
  std::string title;      ///< plain text
  std::string summary;    ///< plain text (RSS description, Atom summary or content)
  std::string link;       ///< where the full story is, may be empty
  std::string published;  ///< as the feed writes it (RSS pubDate, Atom updated/published)
};

struct Feed {
  std::string title;  ///< the channel's / feed's title
  std::string link;
  std::vector<FeedItem> items;  ///< in the feed's order (newest first, by convention)
};

/// The largest feed read (bytes); a larger one is refused before it is parsed.
inline constexpr size_t kMaxFeedBytes = 16 * 1024 * 1024;

/// Reads an RSS 2.0 or Atom feed's XML. sourceName names it in errors. Items without a title or
/// a summary are kept when they have one of the two. Throws DataError naming the source and the
/// line for XML that is not well formed, a document that is neither RSS nor Atom, or a feed larger
/// than kMaxFeedBytes.
Feed parseFeed(std::string_view xml, const std::string& sourceName);

/// Reads a feed file, or a URL on this machine (http://127.0.0.1:PORT/..., http://localhost/...;
/// any other host is refused: the newscaster reads only feeds it is given). Throws IoError /
/// DataError.
Feed readFeed(const std::string& fileOrUrl);

/// Plain text of a piece of HTML (an RSS description): tags dropped (a <br>, <p> or block tag
/// becomes a space), character and entity references decoded, white space folded.
std::string plainTextOfHtml(std::string_view html);

}  // namespace thead::core
