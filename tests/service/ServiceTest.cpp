// thead serve's service and HTTP front on the player tests' virtual talent: replies a client
// reads (ffprobe on the MP4, the script's JSON and WAV), errors with their codes, the bounds
// (queue, text, body, time), a client that leaves, the token, and a drain that answers everyone.
#include <atomic>
#include <fstream>
#include <future>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../player/PlayerFixture.h"
#include "HttpClient.h"
#include "TestSupport.h"
#include "thead/service/HelpDesk.h"
#include "thead/service/HttpServer.h"
#include "thead/speech/Tts.h"

using namespace thead::core;
using thead::test::httpRequest;
using thead::test::HttpResult;
using thead::test::probeSeconds;

namespace {

/// A text that takes the virtual talent several seconds to render.
std::string longText() {
  std::string t;
  for (int i = 0; i < 8; ++i) t += "The quick brown fox jumps over the lazy dog near the river bank. ";
  return t;
}

std::string synthBody(const std::string& text, const std::string& format = "mp4") {
  return nlohmann::json{{"text", text}, {"format", format}}.dump();
}

/// A service and its server over the fixture's model, on a free port.
struct Served {
  std::unique_ptr<SynthService> service;
  std::unique_ptr<HttpServer> server;
  explicit Served(ServiceOptions so = {}, HttpServerOptions ho = {}) {
    auto& f = thead::test::fixture();
    const auto model = f.model;
    const auto head = f.head;
    so.idleSeconds = 1;
    service = std::make_unique<SynthService>([model, head] { return TalkingHead::open(model, head); }, so);
    ho.port = 0;
    server = std::make_unique<HttpServer>(*service, ho);
  }
  int port() const { return server->port(); }
};

}  // namespace

TEST(SynthRequestTest, ReadsTheFieldsAndNamesWhatToFix) {
  ServiceOptions o;
  o.maxTextChars = 20;
  const SynthRequest r =
      parseSynthRequest(R"({"text": "Hello.", "voice": "slt", "renderer": "3d", "format": "script", "seed": 7})", o);
  EXPECT_EQ(r.text, "Hello.");
  EXPECT_EQ(r.voice, "slt");
  EXPECT_EQ(r.renderer, "3d");
  EXPECT_EQ(r.format, SynthFormat::Script);
  EXPECT_EQ(r.seed, 7u);
  auto codeOf = [&](const std::string& body) -> std::pair<int, std::string> {
    try {
      parseSynthRequest(body, o);
    } catch (const RequestError& e) {
      EXPECT_FALSE(e.error().message.empty());
      return {e.error().status, e.error().code};
    }
    return {200, ""};
  };
  EXPECT_EQ(codeOf("not json"), std::make_pair(400, std::string("bad_json")));
  EXPECT_EQ(codeOf("[1, 2]"), std::make_pair(400, std::string("bad_json")));
  EXPECT_EQ(codeOf("{}"), std::make_pair(400, std::string("no_text")));
  EXPECT_EQ(codeOf(R"({"text": 5})"), std::make_pair(400, std::string("no_text")));
  EXPECT_EQ(codeOf(R"({"text": "   "})"), std::make_pair(400, std::string("no_text")));
  EXPECT_EQ(codeOf(R"({"text": "this text is longer than twenty"})"),
            std::make_pair(413, std::string("text_too_long")));
  EXPECT_EQ(codeOf(R"({"text": "éééééééééééééééééééé"})"), std::make_pair(200, std::string()));  // 20 characters
  EXPECT_EQ(codeOf(R"({"text": "hi", "voice": "hal"})"), std::make_pair(400, std::string("bad_voice")));
  EXPECT_EQ(codeOf(R"({"text": "hi", "renderer": "2d"})"), std::make_pair(400, std::string("bad_renderer")));
  EXPECT_EQ(codeOf(R"({"text": "hi", "format": "gif"})"), std::make_pair(400, std::string("bad_format")));
  EXPECT_EQ(codeOf(R"({"text": "hi", "seed": -1})"), std::make_pair(400, std::string("bad_field")));
  EXPECT_EQ(codeOf(R"({"text": "hi", "speed": 2})"), std::make_pair(400, std::string("bad_field")));
  EXPECT_EQ(codeOf("{\"text\": \"\xff\xfe\"}"), std::make_pair(400, std::string("bad_json")));
  EXPECT_EQ(codeOf(std::string(10000, '[') + std::string(10000, ']')), std::make_pair(400, std::string("bad_json")));
}

TEST(HttpServerOptionsTest, AnythingButLoopbackNeedsAToken) {
  HttpServerOptions o;
  std::string why;
  EXPECT_TRUE(o.isValid(&why)) << why;
  o.bind = "0.0.0.0";
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_NE(why.find("--token-file"), std::string::npos) << why;
  o.token = "secret";
  EXPECT_TRUE(o.isValid(&why)) << why;
  EXPECT_TRUE(isLoopbackAddress("127.0.0.1"));
  EXPECT_TRUE(isLoopbackAddress("::1"));
  EXPECT_FALSE(isLoopbackAddress("192.168.1.2"));
}

TEST(ServeTest, AnswersWithAnMp4AndAScriptThatClientsRead) {
  Served s;
  const HttpResult health = httpRequest(s.port(), "GET", "/v1/health");
  EXPECT_EQ(health.status, 200);
  EXPECT_EQ(nlohmann::json::parse(health.body).at("status"), "ok");
  const HttpResult model = httpRequest(s.port(), "GET", "/v1/model");
  ASSERT_EQ(model.status, 200);
  const auto m = nlohmann::json::parse(model.body);
  EXPECT_EQ(m.at("width"), 640);
  EXPECT_EQ(m.at("height"), 480);
  EXPECT_EQ(m.at("expressions").size(), 1u);  // the fixture's smile
  EXPECT_EQ(m.at("voices").size(), 4u);

  thead::test::TempDir dir;
  const HttpResult video = httpRequest(s.port(), "POST", "/v1/synth", synthBody("Hello there, how are you?"));
  ASSERT_EQ(video.status, 200) << video.body;
  EXPECT_EQ(video.header("Content-Type"), "video/mp4");
  thead::test::writeBytes(dir / "reply.mp4", video.body);
  const double audioSeconds = std::stod(video.header("X-Thead-Audio-Seconds"));
  EXPECT_GT(audioSeconds, 1.0);
  constexpr double kDurationTolerance = 0.1;  // s: a frame and the AAC priming
  EXPECT_NEAR(probeSeconds(dir / "reply.mp4", "a:0"), audioSeconds, kDurationTolerance);
  EXPECT_NEAR(probeSeconds(dir / "reply.mp4", "v:0"), audioSeconds, kDurationTolerance);

  const HttpResult script =
      httpRequest(s.port(), "POST", "/v1/synth", synthBody("Hello there, how are you?", "script"));
  ASSERT_EQ(script.status, 200) << script.body;
  const auto j = nlohmann::json::parse(script.body);
  EXPECT_EQ(j.at("script").at("format"), "thead-animation-script");
  EXPECT_EQ(static_cast<int>(j.at("script").at("frames").size()), std::stoi(script.header("X-Thead-Frames")));
  EXPECT_EQ(j.at("audio").at("format"), "wav");
  EXPECT_EQ(j.at("audio").at("data").get<std::string>().substr(0, 5), "UklGR");  // "RIFF" in base64

  const HttpResult idle = httpRequest(s.port(), "GET", "/v1/idle.mp4");
  ASSERT_EQ(idle.status, 200);
  thead::test::writeBytes(dir / "idle.mp4", idle.body);
  EXPECT_NEAR(probeSeconds(dir / "idle.mp4", "v:0"), 1.0, 0.35);

  const HttpResult page = httpRequest(s.port(), "GET", "/");
  EXPECT_EQ(page.status, 200);
  EXPECT_NE(page.body.find("/v1/synth"), std::string::npos);
  const HttpResult metrics = httpRequest(s.port(), "GET", "/metrics");
  EXPECT_NE(metrics.body.find("thead_http_requests_total{path=\"/v1/synth\",status=\"200\"} 2"), std::string::npos)
      << metrics.body;
  EXPECT_NE(metrics.body.find("thead_synth_latency_seconds{quantile=\"0.99\"}"), std::string::npos);
}

TEST(ServeTest, ConcurrentClientsEachGetTheirOwnSentence) {
  ServiceOptions so;
  so.workers = 2;
  so.queueLength = 16;
  Served s(so);
  // Sentences of different lengths: a reply given to another request shows in its sound's length.
  std::vector<std::string> texts;
  for (int i = 0; i < 6; ++i) {
    std::string t = "Sentence " + std::to_string(i);
    for (int k = 0; k < i; ++k) t += " and more";
    texts.push_back(t + ".");
  }
  constexpr int kRequests = 12;
  std::vector<std::future<HttpResult>> replies;
  for (int i = 0; i < kRequests; ++i)
    replies.push_back(std::async(std::launch::async, [&, i] {
      return httpRequest(s.port(), "POST", "/v1/synth", synthBody(texts[i % texts.size()], i % 2 ? "mp4" : "script"));
    }));
  constexpr double kSameSound = 0.002;  // s: the same TTS, the same length
  for (int i = 0; i < kRequests; ++i) {
    const HttpResult r = replies[i].get();
    ASSERT_EQ(r.status, 200) << r.body;
    const double expected = synthesize(texts[i % texts.size()]).audio.duration().count();
    EXPECT_NEAR(std::stod(r.header("X-Thead-Audio-Seconds")), expected, kSameSound) << "request " << i;
  }
  EXPECT_EQ(s.service->counts().completed, kRequests);
  EXPECT_EQ(s.service->counts().rejected, 0);
}

TEST(HelpDeskTest, TheParametersAreThePlanAndTheClientRendersThemWithItsOwnModel) {
  Served s;
  auto& f = thead::test::fixture();
  RemoteRequest rq;
  rq.url = "http://127.0.0.1:" + std::to_string(s.port());
  rq.text = "Hello, this is the help desk.";
  const RemoteAnimation a = fetchRemoteAnimation(rq);
  SynthesisOptions o;
  const AnimationPlan plan = planAnimation(*f.th, SpeechInput::fromText(rq.text), o);
  ASSERT_EQ(a.frames.size(), plan.frames.size());
  constexpr float kBlendStep = 0.0005f;  // weights sent in thousandths
  for (size_t i = 0; i < plan.frames.size(); ++i) {
    EXPECT_EQ(a.frames[i].mouth, plan.frames[i].mouth) << i;
    EXPECT_EQ(a.frames[i].mouthBlend, plan.frames[i].mouthBlend) << i;
    EXPECT_NEAR(a.frames[i].blend, plan.frames[i].blend, kBlendStep) << i;
    EXPECT_EQ(a.frames[i].eyes, plan.frames[i].eyes) << i;
    EXPECT_EQ(a.frames[i].base, plan.frames[i].base) << i;
  }
  constexpr double kOpusPadding = 0.03;  // s
  EXPECT_NEAR(a.audio.duration().count(), plan.audio.duration().count(), kOpusPadding);
  EXPECT_NO_THROW(checkAnimationAgainst(a, *f.th));
  // The client renders the first frame as the server would have.
  auto renderer = makeHeadRenderer(*f.th, HeadRendererKind::TwoAndHalfD);
  EXPECT_EQ(renderer->render(a.frames[0]).size(), cv::Size(640, 480));
  // A few kbit/s: far less than the same sentence as video.
  rq.format = "mp4";
  const HttpReply video = postSynth(rq);
  ASSERT_EQ(video.status, 200);
  EXPECT_LT(a.replyBytes * 3, video.body.size());
  RemoteAnimation other = a;
  other.fingerprint = "0000000000000000";
  std::string why;
  try {
    checkAnimationAgainst(other, *f.th);
  } catch (const DataError& e) {
    why = e.what();
  }
  EXPECT_NE(why.find("another model"), std::string::npos) << why;
  other = a;
  other.frames[3].base = 99999999;
  EXPECT_THROW(checkAnimationAgainst(other, *f.th), DataError);
  EXPECT_THROW(parseAnimationParams("{}"), DataError);
  EXPECT_THROW(parseAnimationParams(R"({"format": "thead-params", "version": 1, "fps": 30, "frames": 2, "mouth": [1],
      "eyes": [1, 1], "base": [1, 1], "blends": [], "audio": {"codec": "opus", "encoding": "base64", "data": ""}})"),
               DataError);
}

TEST(ServeTest, ErrorsAreJsonWithACodeAndAMessage) {
  ServiceOptions so;
  so.maxTextChars = 100;
  HttpServerOptions ho;
  ho.maxRequestBytes = 4096;
  Served s(so, ho);
  auto codeOf = [](const HttpResult& r) {
    return nlohmann::json::parse(r.body).at("error").at("code").get<std::string>();
  };
  HttpResult r = httpRequest(s.port(), "POST", "/v1/synth", "{\"txt\": 1}");
  EXPECT_EQ(r.status, 400);
  EXPECT_EQ(codeOf(r), "no_text");
  r = httpRequest(s.port(), "POST", "/v1/synth", synthBody(std::string(150, 'a')));
  EXPECT_EQ(r.status, 413);
  EXPECT_EQ(codeOf(r), "text_too_long");
  r = httpRequest(s.port(), "POST", "/v1/synth", synthBody(std::string(5000, 'a')));
  EXPECT_EQ(r.status, 413);
  EXPECT_EQ(codeOf(r), "too_large");
  r = httpRequest(s.port(), "GET", "/v1/synth");
  EXPECT_EQ(r.status, 405);
  EXPECT_EQ(r.header("Allow"), "POST");
  r = httpRequest(s.port(), "GET", "/v2/everything");
  EXPECT_EQ(r.status, 404);
  EXPECT_EQ(codeOf(r), "not_found");
  // The server is still there for the next client.
  EXPECT_EQ(httpRequest(s.port(), "GET", "/v1/health").status, 200);
}

TEST(ServeTest, AFullQueueIsAnswered429WithRetryAfter) {
  ServiceOptions so;
  so.workers = 1;
  so.queueLength = 0;
  so.jobTimeoutSeconds = 1800;  // the long text takes minutes under ThreadSanitizer
  Served s(so);
  auto first =
      std::async(std::launch::async, [&] { return httpRequest(s.port(), "POST", "/v1/synth", synthBody(longText())); });
  for (int i = 0; i < 100 && s.service->counts().running == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const HttpResult second = httpRequest(s.port(), "POST", "/v1/synth", synthBody("Hello."));
  EXPECT_EQ(second.status, 429);
  EXPECT_GE(std::stoi(second.header("Retry-After")), 1);
  EXPECT_EQ(first.get().status, 200);
  EXPECT_EQ(httpRequest(s.port(), "POST", "/v1/synth", synthBody("Hello.")).status, 200);
  EXPECT_EQ(s.service->counts().rejected, 1);
}

TEST(ServeTest, AClientThatLeavesCancelsItsJob) {
  ServiceOptions so;
  so.workers = 1;
  Served s(so);
  {
    boost::asio::io_context ioc;
    boost::asio::ip::tcp::socket socket(ioc);
    socket.connect({boost::asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(s.port())});
    const std::string body = synthBody(longText());
    const std::string request =
        "POST /v1/synth HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: " +
        std::to_string(body.size()) + "\r\n\r\n" + body;
    boost::asio::write(socket, boost::asio::buffer(request));
    for (int i = 0; i < 100 && s.service->counts().running == 0; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }  // closed while rendering
  for (int i = 0; i < 200 && s.service->counts().cancelled == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(s.service->counts().cancelled, 1);
  EXPECT_EQ(s.service->counts().completed, 0);
  EXPECT_EQ(httpRequest(s.port(), "POST", "/v1/synth", synthBody("Hello.")).status, 200);
}

TEST(ServeTest, AJobPastItsTimeIsStopped504) {
  ServiceOptions so;
  so.jobTimeoutSeconds = 0.3;
  Served s(so);
  const HttpResult r = httpRequest(s.port(), "POST", "/v1/synth", synthBody(longText()));
  EXPECT_EQ(r.status, 504);
  EXPECT_EQ(nlohmann::json::parse(r.body).at("error").at("code"), "timeout");
  EXPECT_EQ(s.service->counts().timedOut, 1);
}

TEST(ServeTest, WithATokenTheApiNeedsIt) {
  HttpServerOptions ho;
  ho.token = "s3cret-token";
  Served s({}, ho);
  EXPECT_EQ(httpRequest(s.port(), "GET", "/v1/model").status, 401);
  EXPECT_EQ(httpRequest(s.port(), "GET", "/v1/model", "", {{"Authorization", "Bearer wrong"}}).status, 401);
  EXPECT_EQ(httpRequest(s.port(), "POST", "/v1/synth", synthBody("Hi.")).status, 401);
  EXPECT_EQ(httpRequest(s.port(), "GET", "/v1/model", "", {{"Authorization", "Bearer s3cret-token"}}).status, 200);
  EXPECT_EQ(httpRequest(s.port(), "GET", "/v1/health").status, 200);  // for load balancers
}

TEST(ServeTest, StoppingAnswersEveryAcceptedRequestThenRefusesConnections) {
  ServiceOptions so;
  so.workers = 1;
  so.queueLength = 2;
  Served s(so);
  std::vector<std::future<HttpResult>> replies;
  for (int i = 0; i < 3; ++i)
    replies.push_back(std::async(std::launch::async, [&, i] {
      return httpRequest(s.port(), "POST", "/v1/synth",
                         synthBody("Sentence number " + std::to_string(i) + " of three."));
    }));
  for (int i = 0; i < 100 && s.service->counts().accepted < 3; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_EQ(s.service->counts().accepted, 3);
  const int port = s.port();
  s.server->stop();
  for (auto& r : replies) EXPECT_EQ(r.get().status, 200);
  EXPECT_EQ(s.service->counts().completed, 3);
  EXPECT_EQ(httpRequest(port, "GET", "/v1/health").status, 0);  // nobody listening
}

TEST(ServeBrowserTest, ThePageSpeaksWhatIsTypedAndIdlesBetween) {
  if (thead::test::runCommand("command -v chromium").status != 0)
    GTEST_SKIP() << "chromium is not installed (scripts/install-deps.sh installs it)";
  Served s;
  thead::test::TempDir dir;
  thead::test::HeadlessChromium browser(dir / "profile");
  ASSERT_TRUE(browser.open("http://127.0.0.1:" + std::to_string(s.port()) + "/")) << "chromium did not start";
  ASSERT_TRUE(browser.waitUntil(
      "window.theadState && window.theadState.playing === 'idle' && !document.getElementById('head').paused", 60))
      << "the idle clip did not play";
  browser.evaluate("(() => { const t = document.getElementById('text'); t.value = ''; t.focus(); return true; })()");
  browser.type("Good morning, the news.");
  EXPECT_EQ(browser.evaluate("document.getElementById('text').value"), "Good morning, the news.");
  browser.click("#say");
  auto state = [&] {
    std::string e;
    for (const auto& x : browser.errors()) e += "\n" + x;
    return browser.evaluate("JSON.stringify(window.theadState) + ' ' + document.getElementById('status').textContent")
               .dump() +
           e;
  };
  ASSERT_TRUE(browser.waitUntil("window.theadState.ended === 1", 120))
      << "the reply did not play to its end: " << state();
  const double duration = browser.evaluate("window.theadState.lastDuration").get<double>();
  const double audio = browser.evaluate("window.theadState.lastAudioSeconds").get<double>();
  EXPECT_GT(audio, 1.0);
  EXPECT_NEAR(duration, audio, 0.1);
  EXPECT_TRUE(browser.waitUntil("window.theadState.playing === 'idle' && !document.getElementById('head').paused", 10))
      << "the page did not go back to idling";
  const auto screenshot = browser.call("Page.captureScreenshot", {{"format", "png"}});
  if (screenshot.contains("data")) {  // for a person to look at: build/serve-page.png
    const auto png = std::filesystem::path(THEAD_BINARY_DIR) / "serve-page.png";
    thead::test::writeBytes(dir / "page.b64", screenshot["data"].get<std::string>());
    thead::test::runCommand("base64 -d '" + (dir / "page.b64").string() + "' > '" + png.string() + "'");
  }
  EXPECT_TRUE(browser.errors().empty()) << browser.errors().front();
  EXPECT_EQ(s.service->counts().completed, 1);
}

TEST(ServeCliTest, ServesUntilSigtermThenDrainsAndSaysWhatItDid) {
  auto& f = thead::test::fixture();
  thead::test::TempDir dir;
  const std::string cli = THEAD_CLI;
  const auto log = dir / "log", portFile = dir / "port", pidFile = dir / "pid";
  thead::test::runCommand("'" + cli + "' serve --model '" + f.model.string() + "' --port 0 --port-file '" +
                          portFile.string() + "' --workers 2 > '" + log.string() + "' 2>&1 & echo $! > '" +
                          pidFile.string() + "'");
  int port = 0;
  for (int i = 0; i < 600 && port == 0; ++i) {
    std::ifstream in(portFile);
    if (!(in >> port)) port = 0;
    if (port == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_NE(port, 0) << thead::test::readBytes(log);
  EXPECT_EQ(httpRequest(port, "GET", "/v1/health").status, 200);
  // The help-desk client: the server's parameters rendered with this side's copy of the model.
  const auto speak = thead::test::runCommand("'" + cli + "' speak --connect http://127.0.0.1:" + std::to_string(port) +
                                             " --model '" + f.model.string() + "' 'Hello there.' -o '" +
                                             (dir / "speak.mp4").string() + "' --compare 2>&1");
  EXPECT_EQ(speak.status, 0) << speak.output;
  EXPECT_NE(speak.output.find("first frame"), std::string::npos) << speak.output;
  EXPECT_NE(speak.output.find("the same sentence as H.264"), std::string::npos) << speak.output;
  EXPECT_GT(probeSeconds(dir / "speak.mp4", "a:0"), 0.5);
  auto reply =
      std::async(std::launch::async, [&] { return httpRequest(port, "POST", "/v1/synth", synthBody("Goodbye.")); });
  for (int i = 0;
       i < 100 && httpRequest(port, "GET", "/metrics").body.find("thead_jobs_running 1") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::string pid = thead::test::readBytes(pidFile);
  pid.erase(pid.find_last_not_of(" \n") + 1);
  thead::test::runCommand("kill -TERM " + pid);
  EXPECT_EQ(reply.get().status, 200);  // accepted before the signal: answered
  std::string out;
  for (int i = 0; i < 300; ++i) {
    out = thead::test::readBytes(log);
    if (out.find("stopped:") != std::string::npos && thead::test::runCommand("kill -0 " + pid).status != 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_NE(out.find("serving " + f.model.string() + " at http://127.0.0.1:" + std::to_string(port) + "/"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("SIGTERM: draining"), std::string::npos) << out;
  EXPECT_NE(out.find("stopped: 3 replies"), std::string::npos) << out;  // speak's two and the one at SIGTERM
  EXPECT_EQ(httpRequest(port, "GET", "/v1/health").status, 0);
}

TEST(ServeCliTest, RefusesToServeOtherMachinesWithoutAToken) {
  auto& f = thead::test::fixture();
  thead::test::TempDir dir;
  const std::string cli = THEAD_CLI;
  auto r = thead::test::runCommand("'" + cli + "' serve --model '" + f.model.string() + "' --bind 0.0.0.0 2>&1");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("--token-file"), std::string::npos) << r.output;
  thead::test::writeBytes(dir / "empty-token", "\n");
  r = thead::test::runCommand("'" + cli + "' serve --model '" + f.model.string() + "' --token-file '" +
                              (dir / "empty-token").string() + "' 2>&1");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("holds no token"), std::string::npos) << r.output;
}
