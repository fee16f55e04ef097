// The automated newscaster: items to speak, each rendered (MP4, captions, MPEG-TS), the
// playlists (SMIL 3.0, HLS) and the page, and the manifest that lets a rerun keep what it made.
#include "thead/service/Newscast.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "ServiceUtil.h"
#include "thead/base/Error.h"
#include "thead/base/JsonFields.h"
#include "thead/base/Text.h"
#include "thead/media/Remux.h"
#include "thead/player/Synthesize.h"

namespace thead::core {

extern const std::string_view kNewscastIndexHtml;

namespace fs = std::filesystem;

namespace {

using service_util::escapedXml;

/// A stable name for an item's id, and a check of its text.
std::string stableHash(std::string_view s, size_t digits = 12) { return service_util::fnv64Hex(s, digits); }

/// Feed text made safe for the TTS: no markup of its own (backslash commands, Expr(...)).
std::string withoutMarkup(std::string s) {
  std::replace(s.begin(), s.end(), '\\', ' ');
  for (size_t at; (at = s.find("Expr(")) != std::string::npos;) s.insert(at + 4, " ");
  return s;
}

/// Cut at a sentence end (or a space) at most maxChars characters in.
std::string cutAtSentence(const std::string& s, size_t maxChars) {
  if (s.size() <= maxChars) return s;
  size_t cut = s.find_last_of(".!?", maxChars);
  if (cut == std::string::npos || cut < maxChars / 2) cut = s.find_last_of(' ', maxChars);
  if (cut == std::string::npos) cut = maxChars;
  return s.substr(0, cut + 1);
}

struct PlannedItem {
  FeedItem feed;
  std::string stem;     ///< file name stem under items/
  std::string caption;  ///< the words as the feed wrote them: title, then summary
  std::string spoken;   ///< the TTS input, with its pauses
  std::string textHash;
};

PlannedItem planItem(const FeedItem& item, const NewscastOptions& o) {
  PlannedItem p;
  p.feed = item;
  p.stem = stableHash(item.id, 16);
  std::string title = item.title, summary = cutAtSentence(item.summary, o.maxItemChars);
  if (!title.empty() && std::string(".!?:").find(title.back()) == std::string::npos) title += ".";
  p.caption = title.empty() ? summary : summary.empty() ? title : title + " " + summary;
  const std::string pause = "\\!si=" + std::to_string(o.pauseMs) + " ";
  p.spoken = pause + withoutMarkup(title) + " " + (summary.empty() ? "" : pause + withoutMarkup(summary) + " ") + pause;
  p.textHash = stableHash(p.spoken + "|" + o.voice + "|" + o.renderer + "|" + std::to_string(o.crf), 16);
  return p;
}

struct SiteFiles {
  fs::path site;
  fs::path mp4(const std::string& stem) const { return site / "items" / (stem + ".mp4"); }
  fs::path vtt(const std::string& stem) const { return site / "items" / (stem + ".vtt"); }
  fs::path ts(const std::string& stem) const { return site / "items" / (stem + ".ts"); }
  fs::path smil(const std::string& stem) const { return site / "smil" / (stem + ".smil"); }
  fs::path manifest() const { return site / "newscast.json"; }
};

/// What an earlier run left: item stem -> (text hash, seconds).
std::map<std::string, std::pair<std::string, double>> readManifest(const SiteFiles& files) {
  std::map<std::string, std::pair<std::string, double>> out;
  if (!fs::exists(files.manifest())) return out;
  try {
    std::ifstream in(files.manifest());
    const nlohmann::json j = nlohmann::json::parse(in);
    for (const auto& item : j.at("items"))
      out[item.at("stem").get<std::string>()] = {item.at("text_hash").get<std::string>(),
                                                 item.at("seconds").get<double>()};
  } catch (const std::exception&) {
    out.clear();  // a damaged manifest: everything is rendered again
  }
  return out;
}

bool renderedBefore(const PlannedItem& p, const std::map<std::string, std::pair<std::string, double>>& before,
                    const SiteFiles& files, double* seconds) {
  auto it = before.find(p.stem);
  if (it == before.end() || it->second.first != p.textHash) return false;
  if (!fs::exists(files.mp4(p.stem)) || !fs::exists(files.vtt(p.stem)) || !fs::exists(files.ts(p.stem))) return false;
  *seconds = it->second.second;
  return true;
}

/// The item's MP4, captions and MPEG-TS; returns the speech's length.
double renderItem(const TalkingHead& head, const PlannedItem& p, const NewscastOptions& o, const SiteFiles& files,
                  ProgressSink& progress) {
  SynthesisOptions s;
  s.renderer = *headRendererFromName(o.renderer);
  s.tts.voice = *ttsVoiceFromName(o.voice);
  s.video.crf = o.crf;
  AnimationPlan plan;
  const SynthesisReport r =
      synthesizeVideo(head, SpeechInput::fromText(p.spoken), s, files.mp4(p.stem), progress, &plan);
  if (r.cancelled) return -1;
  const Tier* words = plan.timeline.words();
  writeTextFile(files.vtt(p.stem), webVtt(captionCues(p.caption, words ? *words : Tier::intervalTier("words"))));
  remuxToMpegTs(files.mp4(p.stem), files.ts(p.stem));
  return r.duration.count();
}

/// SMIL 3.0 (W3C, Language profile): the items from `first` on, one after the other (Fig. 3.27).
std::string smilPlaylist(const std::vector<NewscastItemReport>& items, size_t first, const std::string& prefix,
                         int width, int height) {
  std::ostringstream s;
  s << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
       "<smil xmlns=\"http://www.w3.org/ns/SMIL\" version=\"3.0\" baseProfile=\"Language\">\n"
       "  <head>\n    <layout>\n      <root-layout backgroundColor=\"white\" width=\""
    << width << "\" height=\"" << height << "\"/>\n      <region xml:id=\"videoregion\" width=\"" << width
    << "\" height=\"" << height << "\"/>\n    </layout>\n  </head>\n  <body>\n    <seq>\n";
  for (size_t i = first; i < items.size(); ++i)
    s << "      <video src=\"" << prefix << "items/" << items[i].id
      << ".mp4\" region=\"videoregion\" type=\"video/mp4\""
      << " title=\"" << escapedXml(items[i].title) << "\"/>\n";
  s << "    </seq>\n  </body>\n</smil>\n";
  return s.str();
}

/// HLS (RFC 8216) VOD playlist: each item one MPEG-TS segment, a discontinuity between items.
std::string hlsPlaylist(const std::vector<NewscastItemReport>& items) {
  double longest = 1;
  for (const auto& i : items) longest = std::max(longest, i.seconds);
  std::ostringstream s;
  s << "#EXTM3U\n#EXT-X-VERSION:3\n#EXT-X-PLAYLIST-TYPE:VOD\n#EXT-X-TARGETDURATION:"
    << static_cast<int>(std::ceil(longest)) << "\n#EXT-X-MEDIA-SEQUENCE:0\n";
  for (size_t i = 0; i < items.size(); ++i) {
    if (i > 0) s << "#EXT-X-DISCONTINUITY\n";
    std::string title = items[i].title;
    std::replace(title.begin(), title.end(), '\n', ' ');
    std::replace(title.begin(), title.end(), ',', ' ');
    char d[32];
    std::snprintf(d, sizeof d, "%.3f", items[i].seconds);
    s << "#EXTINF:" << d << "," << title << "\nitems/" << items[i].id << ".ts\n";
  }
  s << "#EXT-X-ENDLIST\n";
  return s.str();
}

std::string indexPage(const std::vector<PlannedItem>& planned, const std::vector<NewscastItemReport>& items,
                      const std::string& title) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& i : items) {
    auto p = std::find_if(planned.begin(), planned.end(), [&](const PlannedItem& x) { return x.stem == i.id; });
    list.push_back({{"title", i.title},
                    {"summary", p->feed.summary},
                    {"link", p->feed.link},
                    {"video", "items/" + i.id + ".mp4"},
                    {"captions", "items/" + i.id + ".vtt"},
                    {"seconds", i.seconds}});
  }
  std::string data = list.dump();
  for (size_t at; (at = data.find("</")) != std::string::npos;) data.replace(at, 2, "<\\/");  // no </script> in it
  std::string page(kNewscastIndexHtml);
  const std::string marker = "/*ITEMS*/[]/*ITEMS*/";
  page.replace(page.find(marker), marker.size(), data);
  for (size_t at; (at = page.find("{{TITLE}}")) != std::string::npos;) page.replace(at, 9, escapedXml(title));
  return page;
}

void writeManifest(const SiteFiles& files, const std::vector<PlannedItem>& planned,
                   const std::vector<NewscastItemReport>& items, const std::string& title) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& i : items) {
    auto p = std::find_if(planned.begin(), planned.end(), [&](const PlannedItem& x) { return x.stem == i.id; });
    list.push_back({{"stem", i.id},
                    {"id", p->feed.id},
                    {"title", i.title},
                    {"published", p->feed.published},
                    {"text_hash", p->textHash},
                    {"seconds", i.seconds}});
  }
  writeTextFile(
      files.manifest(),
      nlohmann::json{{"format", "thead-newscast"}, {"version", 1}, {"title", title}, {"items", list}}.dump(2) + "\n");
}

/// Removes what earlier runs made for items no longer in the feed; returns how many.
int removeStale(const SiteFiles& files, const std::map<std::string, std::pair<std::string, double>>& before,
                const std::vector<PlannedItem>& planned) {
  int removed = 0;
  for (const auto& entry : before) {
    const std::string& stem = entry.first;  // not a structured binding: clang 14 cannot capture one
    if (std::any_of(planned.begin(), planned.end(), [&](const PlannedItem& p) { return p.stem == stem; })) continue;
    std::error_code ec;
    for (const fs::path& f : {files.mp4(stem), files.vtt(stem), files.ts(stem), files.smil(stem)}) fs::remove(f, ec);
    ++removed;
  }
  return removed;
}

}  // namespace

bool NewscastOptions::isValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (maxItems < 1 || maxItems > 1000) return fail("--max-items must be 1-1000");
  if (!ttsVoiceFromName(voice)) return fail("unknown voice \"" + voice + "\" (kal16, slt, rms, awb)");
  if (!headRendererFromName(renderer)) return fail("--renderer must be 2.5d or 3d");
  if (pauseMs < 0 || pauseMs > 5000) return fail("the pause must be 0-5000 ms");
  if (maxItemChars < 20) return fail("an item's text limit must be at least 20 characters");
  if (crf < 0 || crf > 51) return fail("crf must be 0-51");
  return true;
}

std::string NewscastReport::summary() const {
  std::string s = std::to_string(items.size()) + " items on the page: " + std::to_string(rendered) + " rendered, " +
                  std::to_string(kept) + " kept from before";
  if (removed) s += ", " + std::to_string(removed) + " no longer in the feed removed";
  if (!failures.empty()) s += "; " + std::to_string(failures.size()) + " failed";
  if (cancelled) s += " (cancelled)";
  return s;
}

NewscastReport makeNewscast(const TalkingHead& head, const Feed& feed, const fs::path& site,
                            const NewscastOptions& options, ProgressSink& progress) {
  std::string why;
  if (!options.isValid(&why)) throw DataError(why);
  const SiteFiles files{site};
  std::error_code ec;
  fs::create_directories(site / "items", ec);
  fs::create_directories(site / "smil", ec);
  if (ec) throw IoError("cannot make the site folder: " + ec.message(), ErrorContext::inFile(site));
  const std::string title = !options.title.empty() ? options.title : !feed.title.empty() ? feed.title : "News";

  std::vector<PlannedItem> planned;
  for (const auto& item : feed.items) {
    if (static_cast<int>(planned.size()) >= options.maxItems) break;
    PlannedItem p = planItem(item, options);
    if (std::none_of(planned.begin(), planned.end(), [&](const PlannedItem& x) { return x.stem == p.stem; }))
      planned.push_back(std::move(p));
  }
  const auto before = readManifest(files);

  NewscastReport report;
  for (size_t i = 0; i < planned.size(); ++i) {
    const PlannedItem& p = planned[i];
    if (!report.cancelled && progress.cancelRequested()) report.cancelled = true;
    progress.report(static_cast<double>(i) / static_cast<double>(planned.size()), "item " + p.feed.title);
    NewscastItemReport r{p.stem, p.feed.title.empty() ? p.caption.substr(0, 60) : p.feed.title, 0, false};
    if (renderedBefore(p, before, files, &r.seconds)) {
      ++report.kept;
    } else if (report.cancelled) {
      continue;  // cancelled: only what is already made goes on the page
    } else {
      try {
        SubProgress sub(progress, static_cast<double>(i) / planned.size(), static_cast<double>(i + 1) / planned.size());
        r.seconds = renderItem(head, p, options, files, sub);
        if (r.seconds < 0) {
          report.cancelled = true;
          continue;
        }
        r.rendered = true;
        ++report.rendered;
      } catch (const Error& e) {
        report.failures.push_back("\"" + r.title + "\": " + e.what());
        continue;
      }
    }
    report.items.push_back(r);
  }
  report.removed = removeStale(files, before, planned);

  const int width = head.camera().width, height = head.camera().height;
  writeTextFile(site / "news.smil", smilPlaylist(report.items, 0, "", width, height));
  for (size_t i = 0; i < report.items.size(); ++i)
    writeTextFile(files.smil(report.items[i].id), smilPlaylist(report.items, i, "../", width, height));
  writeTextFile(site / "news.m3u8", hlsPlaylist(report.items));
  writeTextFile(site / "index.html", indexPage(planned, report.items, title));
  writeManifest(files, planned, report.items, title);
  progress.report(1, "done");
  return report;
}

}  // namespace thead::core
