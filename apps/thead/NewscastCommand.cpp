// thead newscast FEED -o SITE --model M: the automated newscaster (thesis §3.6.1) -- an RSS or Atom
// feed becomes a web site of the talent reading each item, with captions, SMIL and HLS playlists.
#include <cstdio>
#include <filesystem>

#include "Commands.h"
#include "ConsoleProgress.h"
#include "thead/base/Error.h"
#include "thead/service/Newscast.h"

namespace thead::app {

namespace {

struct NewscastArgs {
  std::string feed, site, model;
  core::NewscastOptions options;
};

int runNewscast(NewscastArgs& a) {
  std::string why;
  if (!a.options.isValid(&why)) throw core::DataError(why);
  const core::Feed feed = core::readFeed(a.feed);
  std::printf("feed %s: \"%s\", %zu items\n", a.feed.c_str(), feed.title.c_str(), feed.items.size());
  if (feed.items.empty()) throw core::DataError("the feed " + a.feed + " has no items with a title or a summary");
  const core::TalkingHead head = openTalkingHead(a.model);
  core::NewscastReport r;
  {
    ConsoleProgress progress;
    r = core::makeNewscast(head, feed, a.site, a.options, progress);
  }
  for (const auto& f : r.failures) std::printf("failed: %s\n", f.c_str());
  std::printf("%s\n", r.summary().c_str());
  double seconds = 0;
  for (const auto& i : r.items) seconds += i.seconds;
  std::printf("site: %s/index.html (%.0f s of news; playlists news.smil, news.m3u8)\n", a.site.c_str(), seconds);
  return r.cancelled || (r.items.empty() && !r.failures.empty()) ? 1 : 0;
}

}  // namespace

void addNewscastCommand(CLI::App& app, CommandRun& run) {
  auto a = std::make_shared<NewscastArgs>();
  CLI::App* s = app.add_subcommand(
      "newscast", "The automated newscaster: a news feed (RSS 2.0 or Atom) read by the talent, as a web site");
  s->add_option("FEED", a->feed, "feed file, or an http:// URL on this machine")->required();
  s->add_option("-o,--output", a->site, "site folder (index.html, items/, news.smil, news.m3u8); a rerun updates it")
      ->required();
  s->add_option("--model", a->model, "talent model folder (thead build-db)")->required();
  s->add_option("--max-items", a->options.maxItems, "the feed's first N items (default 20)")
      ->check(CLI::Range(1, 1000));
  s->add_option("--voice", a->options.voice, "TTS voice: kal16 (default), slt, rms, awb");
  s->add_option("--renderer", a->options.renderer, "2.5d (default) or 3d");
  s->add_option("--pause", a->options.pauseMs,
                "ms of silence between headline and summary and at each end (default 500)")
      ->check(CLI::Range(0, 5000));
  s->add_option("--max-item-chars", a->options.maxItemChars,
                "an item's text is cut at a sentence end past this (default 1500)")
      ->check(CLI::Range(20, 100000));
  s->add_option("--title", a->options.title, "the page's title (default: the feed's)");
  s->add_option("--crf", a->options.crf, "H.264 quality (default 23)")->check(CLI::Range(0, 51));
  s->callback([a, &run] { run = [a] { return runNewscast(*a); }; });
}

}  // namespace thead::app
