// RSS 2.0 and Atom feeds read with libxml2 (no network, no external entities), and a loopback
// HTTP fetch of a feed URL (Boost.Beast).
#include "thead/service/Feed.h"

#include <cctype>
#include <cstring>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

#include <libxml/parser.h>
#include <libxml/tree.h>

#include "HttpFetch.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/service/HttpServer.h"

namespace thead::core {

namespace {

constexpr const char* kAtomNs = "http://www.w3.org/2005/Atom";

bool named(const xmlNode* n, const char* name) {
  return n->type == XML_ELEMENT_NODE && std::strcmp(reinterpret_cast<const char*>(n->name), name) == 0;
}
bool inAtom(const xmlNode* n) {
  return n->ns && n->ns->href && std::strcmp(reinterpret_cast<const char*>(n->ns->href), kAtomNs) == 0;
}
/// An RSS element: no namespace (a <media:title> is another thing).
bool rssNamed(const xmlNode* n, const char* name) { return named(n, name) && n->ns == nullptr; }

std::string contentOf(const xmlNode* n) {
  xmlChar* c = xmlNodeGetContent(n);
  std::string s = c ? reinterpret_cast<const char*>(c) : "";
  xmlFree(c);
  return s;
}
std::string attributeOf(const xmlNode* n, const char* name) {
  xmlChar* c = xmlGetProp(n, reinterpret_cast<const xmlChar*>(name));
  std::string s = c ? reinterpret_cast<const char*>(c) : "";
  xmlFree(c);
  return s;
}

/// White space runs folded to one space, ends trimmed.
std::string folded(std::string_view s) {
  std::string out;
  bool space = false;
  for (char c : s) {
    if (std::isspace(static_cast<unsigned char>(c))) {
      space = !out.empty();
      continue;
    }
    if (space) out += ' ';
    space = false;
    out += c;
  }
  return out;
}

void appendUtf8(std::string& out, unsigned long cp) {
  if (cp == 0 || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return;
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

/// A character reference's or a common HTML entity's text; nullopt for one it does not know.
std::optional<std::string> entityText(std::string_view name) {
  if (name.size() > 1 && name[0] == '#') {
    const bool hex = name[1] == 'x' || name[1] == 'X';
    const std::string digits(name.substr(hex ? 2 : 1));
    if (digits.empty() || digits.size() > 8) return std::nullopt;
    char* end = nullptr;
    const unsigned long cp = std::strtoul(digits.c_str(), &end, hex ? 16 : 10);
    if (*end) return std::nullopt;
    std::string s;
    appendUtf8(s, cp);
    return s;
  }
  static const std::pair<const char*, const char*> kEntities[] = {
      {"amp", "&"},        {"lt", "<"},         {"gt", ">"},         {"quot", "\""},       {"apos", "'"},
      {"nbsp", " "},       {"mdash", "\u2014"}, {"ndash", "\u2013"}, {"hellip", "\u2026"}, {"rsquo", "\u2019"},
      {"lsquo", "\u2018"}, {"rdquo", "\u201d"}, {"ldquo", "\u201c"}, {"eacute", "\u00e9"}, {"copy", "\u00a9"}};
  for (const auto& [n, t] : kEntities)
    if (name == n) return std::string(t);
  return std::nullopt;
}

/// Elements whose end breaks the text (a space between their words and the next).
bool breaksText(std::string_view tag) {
  static const char* kBlocks[] = {"br", "p", "div", "li", "ul", "ol", "h1", "h2", "h3", "h4", "tr", "td", "blockquote"};
  std::string t;
  for (char c : tag)
    if (std::isalnum(static_cast<unsigned char>(c)))
      t += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const char* b : kBlocks)
    if (t == b) return true;
  return false;
}

std::string fetchLoopback(const std::string& url) {
  const HttpUrl u = parseHttpUrl(url);
  if (!isLoopbackAddress(u.host))
    throw DataError("the feed " + url + " is not on this machine: give a file, or a URL of 127.0.0.1 or localhost");
  const HttpExchange r =
      httpExchange(u, "GET", "", {{"Accept", "application/rss+xml, application/atom+xml, application/xml, text/xml"}},
                   kMaxFeedBytes, "cannot read the feed " + url);
  if (r.status != 200) throw IoError("the feed " + url + " answered " + std::to_string(r.status));
  return r.body;
}

}  // namespace

std::string plainTextOfHtml(std::string_view html) {
  std::string out;
  for (size_t i = 0; i < html.size();) {
    const char c = html[i];
    if (c == '<') {
      const size_t end = html.find('>', i);
      if (end == std::string_view::npos) break;  // a tag never closed: the rest is not text
      std::string_view tag = html.substr(i + 1, end - i - 1);
      if (!tag.empty() && tag[0] == '/') tag.remove_prefix(1);
      const std::string_view name = tag.substr(0, tag.find_first_of(" \t\r\n/"));
      if (breaksText(name)) out += ' ';
      i = end + 1;
    } else if (c == '&') {
      const size_t end = html.find(';', i);
      std::optional<std::string> t;
      if (end != std::string_view::npos && end - i <= 10) t = entityText(html.substr(i + 1, end - i - 1));
      if (t) {
        out += *t;
        i = end + 1;
      } else {
        out += c;
        ++i;
      }
    } else {
      out += c;
      ++i;
    }
  }
  return folded(out);
}

Feed parseFeed(std::string_view xml, const std::string& sourceName) {
  if (xml.size() > kMaxFeedBytes)
    throw DataError("the feed is " + std::to_string(xml.size() >> 20) + " MB; the newscaster reads at most " +
                        std::to_string(kMaxFeedBytes >> 20) + " MB",
                    ErrorContext::inFile(sourceName));
  // Entity declarations are how an XML file asks for exponential expansion or for files of this
  // machine; feeds have no use for them, so a feed that declares any is refused unread.
  if (xml.find("<!ENTITY") != std::string_view::npos)
    throw DataError("the feed declares XML entities (<!ENTITY ...>), which news feeds do not use; refused unread",
                    ErrorContext::inFile(sourceName));
  xmlInitParser();
  std::unique_ptr<xmlParserCtxt, void (*)(xmlParserCtxtPtr)> ctxt(xmlNewParserCtxt(), xmlFreeParserCtxt);
  if (!ctxt) throw DataError("out of memory reading the feed", ErrorContext::inFile(sourceName));
  std::unique_ptr<xmlDoc, void (*)(xmlDocPtr)> doc(
      xmlCtxtReadMemory(ctxt.get(), xml.data(), static_cast<int>(xml.size()), sourceName.c_str(), nullptr,
                        XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING | XML_PARSE_NOCDATA),
      xmlFreeDoc);
  if (!doc) {
    const xmlError* e = xmlCtxtGetLastError(ctxt.get());
    std::string message = e && e->message ? folded(e->message) : "not well-formed XML";
    throw DataError("the feed is not well-formed XML: " + message,
                    e && e->line > 0 ? ErrorContext::atLine(sourceName, e->line) : ErrorContext::inFile(sourceName));
  }
  const xmlNode* root = xmlDocGetRootElement(doc.get());
  Feed feed;
  if (root && named(root, "rss")) {
    const xmlNode* channel = nullptr;
    for (const xmlNode* n = root->children; n; n = n->next)
      if (rssNamed(n, "channel")) channel = n;
    if (!channel) throw DataError("an RSS feed without a <channel>", ErrorContext::inFile(sourceName));
    for (const xmlNode* n = channel->children; n; n = n->next) {
      if (rssNamed(n, "title")) feed.title = folded(contentOf(n));
      if (rssNamed(n, "link")) feed.link = folded(contentOf(n));
      if (!rssNamed(n, "item")) continue;
      FeedItem item;
      std::string encoded;
      for (const xmlNode* f = n->children; f; f = f->next) {
        if (rssNamed(f, "title")) item.title = folded(contentOf(f));
        if (rssNamed(f, "description")) item.summary = plainTextOfHtml(contentOf(f));
        if (named(f, "encoded")) encoded = plainTextOfHtml(contentOf(f));  // content:encoded
        if (rssNamed(f, "link")) item.link = folded(contentOf(f));
        if (rssNamed(f, "guid")) item.id = folded(contentOf(f));
        if (rssNamed(f, "pubDate")) item.published = folded(contentOf(f));
      }
      if (item.summary.empty()) item.summary = encoded;
      feed.items.push_back(std::move(item));
    }
  } else if (root && named(root, "feed") && inAtom(root)) {
    auto textOf = [](const xmlNode* n) {
      const std::string type = attributeOf(n, "type");
      const std::string c = contentOf(n);
      return type == "html" || type == "xhtml" ? plainTextOfHtml(c) : folded(c);
    };
    for (const xmlNode* n = root->children; n; n = n->next) {
      if (!inAtom(n)) continue;
      if (named(n, "title")) feed.title = textOf(n);
      if (named(n, "link") && (attributeOf(n, "rel").empty() || attributeOf(n, "rel") == "alternate"))
        feed.link = attributeOf(n, "href");
      if (!named(n, "entry")) continue;
      FeedItem item;
      std::string content;
      for (const xmlNode* f = n->children; f; f = f->next) {
        if (!inAtom(f)) continue;
        if (named(f, "title")) item.title = textOf(f);
        if (named(f, "summary")) item.summary = textOf(f);
        if (named(f, "content")) content = textOf(f);
        if (named(f, "id")) item.id = folded(contentOf(f));
        if (named(f, "link") && (attributeOf(f, "rel").empty() || attributeOf(f, "rel") == "alternate"))
          item.link = attributeOf(f, "href");
        if (named(f, "updated") && item.published.empty()) item.published = folded(contentOf(f));
        if (named(f, "published")) item.published = folded(contentOf(f));
      }
      if (item.summary.empty()) item.summary = content;
      feed.items.push_back(std::move(item));
    }
  } else {
    throw DataError(
        "not a news feed: the document is neither RSS 2.0 (<rss>) nor Atom (<feed> of " + std::string(kAtomNs) + ")",
        ErrorContext::inFile(sourceName));
  }
  std::vector<FeedItem> kept;
  for (auto& item : feed.items) {
    if (item.title.empty() && item.summary.empty()) continue;
    if (item.id.empty()) item.id = !item.link.empty() ? item.link : item.title;
    kept.push_back(std::move(item));
  }
  feed.items = std::move(kept);
  return feed;
}

Feed readFeed(const std::string& fileOrUrl) {
  if (fileOrUrl.rfind("http://", 0) == 0) return parseFeed(fetchLoopback(fileOrUrl), fileOrUrl);
  if (fileOrUrl.find("://") != std::string::npos)
    throw DataError("the feed " + fileOrUrl + ": give a file, or an http:// URL on this machine");
  std::error_code ec;
  const auto size = std::filesystem::file_size(fileOrUrl, ec);
  if (ec) throw IoError("cannot read the feed " + fileOrUrl + ": " + ec.message());
  if (size > kMaxFeedBytes)
    throw DataError("the feed is " + std::to_string(size >> 20) + " MB; the newscaster reads at most " +
                        std::to_string(kMaxFeedBytes >> 20) + " MB",
                    ErrorContext::inFile(fileOrUrl));
  std::ifstream in(fileOrUrl, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return parseFeed(s.str(), fileOrUrl);
}

}  // namespace thead::core
