// The automated newscaster: feeds read (RSS, Atom, bad ones refused with where), captions on the
// speech, the site on the virtual talent (MP4s ffprobe reads, captions, SMIL, HLS that ffprobe
// plays through, the page), a rerun that renders only what is new, and the page in Chromium.
#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../player/PlayerFixture.h"
#include "HttpClient.h"
#include "TestSupport.h"
#include "thead/base/Error.h"
#include "thead/service/Newscast.h"
#include "thead/speech/Tts.h"

using namespace thead::core;
namespace fs = std::filesystem;
using thead::test::probeSeconds;

namespace {

std::string rss(const std::vector<std::array<std::string, 3>>& items) {  // guid, title, description
  std::string s =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<rss version=\"2.0\" "
      "xmlns:media=\"http://search.yahoo.com/mrss/\"><channel><title>Studio "
      "News</title><link>http://example.org/</link>\n";
  for (const auto& [guid, title, description] : items)
    s += "<item><guid>" + guid + "</guid><title>" + title + "</title><media:title>not this</media:title><description>" +
         description + "</description><link>http://example.org/" + guid +
         "</link><pubDate>Fri, 25 Dec 2026 10:00:00 "
         "GMT</pubDate></item>\n";
  return s + "</channel></rss>\n";
}

std::string refusal(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(FeedTest, ReadsRssWithItsHtmlAndEntitiesAsPlainText) {
  const Feed f = parseFeed(
      rss({{"a1", "Rates &amp; markets", "&lt;p&gt;Stocks rose &#8212; a lot.&lt;/p&gt;&lt;p&gt;Bonds fell.&lt;/p&gt;"},
           {"a2", "Weather", "<![CDATA[<b>Sunny</b> &amp; warm]]>"}}),
      "news.xml");
  EXPECT_EQ(f.title, "Studio News");
  ASSERT_EQ(f.items.size(), 2u);
  EXPECT_EQ(f.items[0].id, "a1");
  EXPECT_EQ(f.items[0].title, "Rates & markets");
  EXPECT_EQ(f.items[0].summary, "Stocks rose \u2014 a lot. Bonds fell.");
  EXPECT_EQ(f.items[0].link, "http://example.org/a1");
  EXPECT_EQ(f.items[0].published, "Fri, 25 Dec 2026 10:00:00 GMT");
  EXPECT_EQ(f.items[1].summary, "Sunny & warm");
}

TEST(FeedTest, ReadsAtom) {
  const Feed f = parseFeed(
      R"(<?xml version="1.0" encoding="utf-8"?>
<feed xmlns="http://www.w3.org/2005/Atom"><title>Lab notes</title><link href="http://example.org/"/>
<entry><id>urn:uuid:1</id><title>First</title><link rel="alternate" href="http://example.org/1"/>
<updated>2026-12-25T10:00:00Z</updated><summary type="html">&lt;i&gt;Hello&lt;/i&gt; there.</summary></entry>
<entry><id>urn:uuid:2</id><title type="text">5 &lt; 6</title><content type="text">Only content.</content></entry>
</feed>)",
      "lab.atom");
  EXPECT_EQ(f.title, "Lab notes");
  ASSERT_EQ(f.items.size(), 2u);
  EXPECT_EQ(f.items[0].id, "urn:uuid:1");
  EXPECT_EQ(f.items[0].summary, "Hello there.");
  EXPECT_EQ(f.items[0].link, "http://example.org/1");
  EXPECT_EQ(f.items[1].title, "5 < 6");  // text, not HTML
  EXPECT_EQ(f.items[1].summary, "Only content.");
}

TEST(FeedTest, BadFeedsAreRefusedSayingWhere) {
  std::string why =
      refusal([] { parseFeed("<rss><channel><title>x</title>\n<item><title>y</item></channel></rss>", "bad.xml"); });
  EXPECT_NE(why.find("bad.xml:2"), std::string::npos) << why;
  EXPECT_NE(why.find("not well-formed"), std::string::npos) << why;
  why = refusal([] { parseFeed("<html><body>news</body></html>", "page.html"); });
  EXPECT_NE(why.find("neither RSS 2.0"), std::string::npos) << why;
  why = refusal([] { parseFeed("", "empty.xml"); });
  EXPECT_NE(why.find("empty.xml"), std::string::npos) << why;
  // Entities that expand a billion times are refused by the parser, not expanded.
  std::string laughs = "<?xml version=\"1.0\"?><!DOCTYPE rss [<!ENTITY a \"lollollollol\">";
  const std::string names = "abcdefghij";
  for (size_t i = 1; i < names.size(); ++i) {
    laughs += "<!ENTITY " + names.substr(i, 1) + " \"";
    for (int k = 0; k < 10; ++k) laughs += "&" + names.substr(i - 1, 1) + ";";
    laughs += "\">";
  }
  laughs += "]><rss><channel><item><title>&j;</title></item></channel></rss>";
  const auto t0 = std::chrono::steady_clock::now();
  why = refusal([&] { parseFeed(laughs, "laughs.xml"); });
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(10));
  EXPECT_NE(why.find("laughs.xml"), std::string::npos) << why;
  EXPECT_NE(why.find("entities"), std::string::npos) << why;
  why = refusal([] { parseFeed(std::string(kMaxFeedBytes + 1, ' '), "huge.xml"); });
  EXPECT_NE(why.find("at most 16 MB"), std::string::npos) << why;
  why = refusal([] { readFeed("http://example.org/feed.xml"); });
  EXPECT_NE(why.find("not on this machine"), std::string::npos) << why;
  why = refusal([] { readFeed("/no/such/feed.xml"); });
  EXPECT_NE(why.find("cannot read the feed"), std::string::npos) << why;
}

TEST(FeedTest, ReadsAFeedUrlOnThisMachine) {
  boost::asio::io_context ioc;
  boost::asio::ip::tcp::acceptor acceptor(ioc, {boost::asio::ip::make_address("127.0.0.1"), 0});
  const int port = acceptor.local_endpoint().port();
  const std::string body = rss({{"u1", "Served", "Over HTTP."}});
  std::thread server([&] {
    boost::asio::ip::tcp::socket s(ioc);
    acceptor.accept(s);
    boost::beast::flat_buffer b;
    boost::beast::http::request<boost::beast::http::string_body> rq;
    boost::beast::http::read(s, b, rq);
    boost::beast::http::response<boost::beast::http::string_body> r{boost::beast::http::status::ok, 11};
    r.set(boost::beast::http::field::content_type, "application/rss+xml");
    r.body() = rq.target() == "/news.xml" ? body : "";
    r.prepare_payload();
    boost::beast::http::write(s, r);
  });
  const Feed f = readFeed("http://127.0.0.1:" + std::to_string(port) + "/news.xml");
  server.join();
  ASSERT_EQ(f.items.size(), 1u);
  EXPECT_EQ(f.items[0].summary, "Over HTTP.");
}

TEST(CaptionsTest, TheFeedsWordsAreTimedOnTheSpeech) {
  const std::string text =
      "Hello, world. It's 25 degrees in New York today, Dr. Smith says, and rising. Rates & bonds fell.";
  const TtsResult tts = synthesize(text);
  const auto cues = captionCues(text, *tts.timeline.words(), 30);
  ASSERT_GE(cues.size(), 3u);
  std::string joined;
  for (size_t i = 0; i < cues.size(); ++i) {
    joined += (i ? " " : "") + cues[i].text;
    EXPECT_LE(cues[i].text.size(), 30u) << cues[i].text;
    EXPECT_LT(cues[i].begin.count(), cues[i].end.count());
    if (i) EXPECT_GE(cues[i].begin.count(), cues[i - 1].end.count() - 1e-9);
  }
  EXPECT_EQ(joined, text);                   // every word as written, "25" and "Dr." included
  EXPECT_EQ(cues[0].text, "Hello, world.");  // cut at the sentence end
  const Tier* words = tts.timeline.words();
  double worldEnd = 0, smithEnd = 0, fellEnd = 0;
  for (const auto& w : words->intervals) {
    if (w.text == "world") worldEnd = w.range.end.count();
    if (w.text == "smith") smithEnd = w.range.end.count();
    if (w.text == "fell") fellEnd = w.range.end.count();
  }
  EXPECT_EQ(cues.back().text, "Rates & bonds fell.");  // "&", not said, does not shift the words after it
  EXPECT_NEAR(cues.back().end.count(), fellEnd, 0.001);
  constexpr double kTolerance = 0.001;
  EXPECT_NEAR(cues[0].end.count(), std::max(worldEnd, cues[0].begin.count() + 0.5), kTolerance);
  bool smithCue = false;
  for (const auto& c : cues)
    if (c.text.find("Smith") != std::string::npos)
      smithCue = c.begin.count() < smithEnd && c.end.count() >= smithEnd - kTolerance;
  EXPECT_TRUE(smithCue);
  const std::string vtt = webVtt(cues);
  EXPECT_EQ(vtt.substr(0, 8), "WEBVTT\n\n");
  EXPECT_NE(vtt.find("1\n00:00:00."), std::string::npos) << vtt;
}

TEST(NewscastTest, AFeedBecomesASiteAndARerunRendersOnlyWhatIsNew) {
  auto& fx = thead::test::fixture();
  thead::test::TempDir dir;
  const fs::path site = dir / "site";
  NullProgress progress;
  NewscastOptions o;
  o.pauseMs = 200;
  Feed feed = parseFeed(rss({{"n1", "Good morning", "The studio opens today."},
                             {"n2", "Weather", "Sunny &amp; warm, 25 degrees."},
                             {"n3", "Sport", "The home team won."}}),
                        "feed.xml");
  NewscastReport r = makeNewscast(*fx.th, feed, site, o, progress);
  EXPECT_TRUE(r.failures.empty()) << r.failures.front();
  ASSERT_EQ(r.items.size(), 3u);
  EXPECT_EQ(r.rendered, 3);
  double total = 0;
  for (const auto& i : r.items) {
    const fs::path mp4 = site / "items" / (i.id + ".mp4");
    constexpr double kDurationTolerance = 0.1;  // s
    EXPECT_NEAR(probeSeconds(mp4), i.seconds, kDurationTolerance) << i.title;
    const std::string bytes = thead::test::readBytes(mp4);
    EXPECT_LT(bytes.find("moov"), bytes.find("mdat")) << "index first (faststart)";
    const std::string vtt = thead::test::readBytes(site / "items" / (i.id + ".vtt"));
    EXPECT_EQ(vtt.substr(0, 6), "WEBVTT");
    EXPECT_TRUE(fs::exists(site / "items" / (i.id + ".ts")));
    EXPECT_TRUE(fs::exists(site / "smil" / (i.id + ".smil")));
    total += i.seconds;
  }
  const std::string weather = thead::test::readBytes(site / "items" / (r.items[1].id + ".vtt"));
  EXPECT_NE(weather.find("Sunny &amp; warm,"), std::string::npos) << weather;  // the feed's words, escaped
  EXPECT_NE(weather.find("25 degrees."), std::string::npos) << weather;
  // HLS: ffprobe plays the playlist through, all items one after the other.
  EXPECT_NEAR(probeSeconds(site / "news.m3u8"), total, 0.5);
  const std::string smil = thead::test::readBytes(site / "news.smil");
  EXPECT_NE(smil.find("version=\"3.0\""), std::string::npos);
  size_t videos = 0;
  for (size_t at = 0; (at = smil.find("<video ", at)) != std::string::npos; ++at) ++videos;
  EXPECT_EQ(videos, 3u);
  const std::string fromSecond = thead::test::readBytes(site / "smil" / (r.items[1].id + ".smil"));
  EXPECT_EQ(fromSecond.find(r.items[0].id), std::string::npos);  // from the item on, as Fig. 3.27
  EXPECT_NE(fromSecond.find("../items/" + r.items[2].id + ".mp4"), std::string::npos);
  const std::string page = thead::test::readBytes(site / "index.html");
  EXPECT_NE(page.find("<title>Studio News</title>"), std::string::npos);
  EXPECT_NE(page.find("\"Good morning\""), std::string::npos);

  // The feed changes: the first item gone, the second rewritten, a new one.
  const auto keptTime = fs::last_write_time(site / "items" / (r.items[2].id + ".mp4"));
  const std::string goneId = r.items[0].id;
  feed = parseFeed(rss({{"n4", "Late news", "A new item."},
                        {"n2", "Weather", "Rain later."},
                        {"n3", "Sport", "The home team won."}}),
                   "feed.xml");
  r = makeNewscast(*fx.th, feed, site, o, progress);
  EXPECT_EQ(r.rendered, 2);  // the new one and the rewritten one
  EXPECT_EQ(r.kept, 1);
  EXPECT_EQ(r.removed, 1);
  ASSERT_EQ(r.items.size(), 3u);
  EXPECT_EQ(r.items[0].title, "Late news");
  EXPECT_FALSE(fs::exists(site / "items" / (goneId + ".mp4")));
  EXPECT_EQ(fs::last_write_time(site / "items" / (r.items[2].id + ".mp4")), keptTime);
  const auto manifest = nlohmann::json::parse(thead::test::readBytes(site / "newscast.json"));
  EXPECT_EQ(manifest.at("items").size(), 3u);
}

TEST(NewscastBrowserTest, ThePagePlaysTheFirstItemAClickPlaysTheThirdCaptionsShow) {
  if (thead::test::runCommand("command -v chromium").status != 0)
    GTEST_SKIP() << "chromium is not installed (scripts/install-deps.sh installs it)";
  auto& fx = thead::test::fixture();
  thead::test::TempDir dir;
  const fs::path site = dir / "site";
  NullProgress progress;
  NewscastOptions o;
  o.pauseMs = 100;
  const Feed feed = parseFeed(rss({{"b1", "One", "First story here."},
                                   {"b2", "Two", "Second story here."},
                                   {"b3", "Three", "Third story, with captions."},
                                   {"b4", "Four", "The last story."}}),
                              "feed.xml");
  const NewscastReport r = makeNewscast(*fx.th, feed, site, o, progress);
  ASSERT_EQ(r.items.size(), 4u);
  thead::test::HeadlessChromium browser(dir / "profile", {"--allow-file-access-from-files"});
  ASSERT_TRUE(browser.open("file://" + (site / "index.html").string())) << "chromium did not start";
  const std::string video = "document.getElementById('head')";
  ASSERT_TRUE(browser.waitUntil("window.newscast.current === 0 && " + video + ".currentTime > 0.3", 60))
      << "the first item did not play";
  browser.click("#item-2 h2");
  EXPECT_TRUE(browser.waitUntil("window.newscast.current === 2 && " + video + ".src.endsWith('items/" + r.items[2].id +
                                    ".mp4') && " + video + ".currentTime > 0.3",
                                30))
      << "clicking the third headline did not play it";
  EXPECT_TRUE(browser.waitUntil(video + ".textTracks.length === 1 && " + video +
                                    ".textTracks[0].mode === 'showing' && " + video + ".textTracks[0].activeCues && " +
                                    video + ".textTracks[0].activeCues.length > 0",
                                30))
      << "no caption shown";
  const std::string cue = browser.evaluate(video + ".textTracks[0].activeCues[0].text").get<std::string>();
  EXPECT_NE(std::string("Three. Third story, with captions.").find(cue), std::string::npos) << cue;
  browser.evaluate("(() => { const v = " + video + "; v.currentTime = v.duration - 0.2; return true; })()");
  EXPECT_TRUE(browser.waitUntil("window.newscast.current === 3", 30)) << "the next item did not follow";
  const auto shot = browser.call("Page.captureScreenshot", {{"format", "png"}});
  if (shot.contains("data")) {
    thead::test::writeBytes(dir / "page.b64", shot["data"].get<std::string>());
    thead::test::runCommand("base64 -d '" + (dir / "page.b64").string() + "' > '" +
                            (fs::path(THEAD_BINARY_DIR) / "newscast-page.png").string() + "'");
  }
  EXPECT_TRUE(browser.errors().empty()) << browser.errors().front();
}
