#pragma once
// The service tests' HTTP client (Boost.Beast over a blocking Asio socket), and a driver of
// headless Chromium over the DevTools protocol (a WebSocket): navigate, evaluate, type, click,
// and the console errors and exceptions the page raised.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

namespace thead::test {

struct HttpResult {
  int status = 0;  ///< 0: no answer (connection refused or broken)
  std::string body;
  std::map<std::string, std::string> headers;
  std::string header(const std::string& name) const {
    auto it = headers.find(name);
    return it == headers.end() ? "" : it->second;
  }
};

inline HttpResult httpRequest(int port, const std::string& method, const std::string& target,
                              const std::string& body = {}, const std::map<std::string, std::string>& headers = {}) {
  namespace http = boost::beast::http;
  HttpResult out;
  try {
    boost::asio::io_context ioc;
    boost::asio::ip::tcp::socket socket(ioc);
    socket.connect({boost::asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)});
    http::request<http::string_body> rq{http::string_to_verb(method), target, 11};
    rq.set(http::field::host, "127.0.0.1");
    for (const auto& [k, v] : headers) rq.set(k, v);
    if (!body.empty()) rq.set(http::field::content_type, "application/json");
    rq.body() = body;
    rq.prepare_payload();
    http::write(socket, rq);
    boost::beast::flat_buffer buffer;
    http::response_parser<http::string_body> parser;
    parser.body_limit(256 * 1024 * 1024);
    http::read(socket, buffer, parser);
    const auto& r = parser.get();
    out.status = r.result_int();
    out.body = r.body();
    for (const auto& f : r) out.headers[std::string(f.name_string())] = std::string(f.value());
  } catch (const std::exception&) {
    out.status = 0;
  }
  return out;
}

/// Seconds of a media file as ffprobe reads it: the container's duration, or one stream's
/// ("a:0", "v:0"); -1 when ffprobe cannot say.
inline double probeSeconds(const std::filesystem::path& file, const std::string& stream = {}) {
  const std::string what =
      stream.empty() ? "-show_entries format=duration" : "-select_streams " + stream + " -show_entries stream=duration";
  FILE* pipe = ::popen(("ffprobe -v error " + what + " -of csv=p=0 '" + file.string() + "' 2>/dev/null").c_str(), "r");
  if (!pipe) return -1;
  char line[128] = {0};
  const bool read = std::fgets(line, sizeof line, pipe) != nullptr;
  ::pclose(pipe);
  return read ? std::atof(line) : -1;
}

/// Headless Chromium with its DevTools endpoint, one page driven over a WebSocket.
class HeadlessChromium {
 public:
  /// extraArguments: more switches (--allow-file-access-from-files for a page read from files).
  explicit HeadlessChromium(const std::filesystem::path& profile, const std::vector<std::string>& extraArguments = {})
      : profile_(profile) {
    std::filesystem::create_directories(profile_);
    std::vector<std::string> args = {"chromium",
                                     "--headless",
                                     "--no-sandbox",
                                     "--disable-gpu",
                                     "--no-first-run",
                                     "--disable-background-networking",
                                     "--disable-component-update",
                                     "--disable-sync",
                                     "--autoplay-policy=no-user-gesture-required",
                                     "--remote-debugging-address=127.0.0.1",
                                     "--remote-debugging-port=0",
                                     "--window-size=1280,900",
                                     "--user-data-dir=" + profile_.string()};
    args.insert(args.end(), extraArguments.begin(), extraArguments.end());
    args.push_back("about:blank");
    pid_ = ::fork();
    if (pid_ == 0) {
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      std::freopen("/dev/null", "w", stderr);
      std::freopen("/dev/null", "w", stdout);
      ::execvp("chromium", argv.data());
      ::_exit(127);
    }
  }
  ~HeadlessChromium() {
    ws_.reset();
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      for (int i = 0; i < 50 && ::waitpid(pid_, nullptr, WNOHANG) == 0; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }

  /// Waits for the DevTools port and opens a page at url; false when Chromium did not come up.
  bool open(const std::string& url) {
    int port = 0;
    for (int i = 0; i < 300 && port == 0; ++i) {
      std::ifstream f(profile_ / "DevToolsActivePort");
      if (!(f >> port)) port = 0;
      if (port == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    if (port == 0) return false;
    const HttpResult page = httpRequest(port, "PUT", "/json/new?" + url);
    if (page.status != 200) return false;
    const std::string wsUrl = nlohmann::json::parse(page.body).at("webSocketDebuggerUrl").get<std::string>();
    const std::string path = wsUrl.substr(wsUrl.find('/', std::string("ws://").size()));
    ws_ = std::make_unique<Ws>(ioc_);
    ws_->next_layer().connect({boost::asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)});
    ws_->handshake("127.0.0.1:" + std::to_string(port), path);
    call("Runtime.enable");
    call("Log.enable");
    call("Page.enable");
    return true;
  }

  /// Sends a DevTools command and returns its result (events that come meanwhile are kept).
  nlohmann::json call(const std::string& method, nlohmann::json params = nlohmann::json::object()) {
    const int id = ++nextId_;
    ws_->write(boost::asio::buffer(nlohmann::json{{"id", id}, {"method", method}, {"params", params}}.dump()));
    for (;;) {
      boost::beast::flat_buffer b;
      ws_->read(b);
      nlohmann::json m = nlohmann::json::parse(boost::beast::buffers_to_string(b.data()));
      if (m.contains("id") && m["id"] == id) return m.value("result", nlohmann::json::object());
      noteEvent(m);
    }
  }
  /// A JavaScript expression's value (awaited when it is a promise).
  nlohmann::json evaluate(const std::string& expression) {
    auto r = call("Runtime.evaluate", {{"expression", expression}, {"returnByValue", true}, {"awaitPromise", true}});
    return r.contains("result") && r["result"].contains("value") ? r["result"]["value"] : nlohmann::json();
  }
  /// Polls a JavaScript condition every 0.1 s until it is true (true) or `seconds` pass (false).
  bool waitUntil(const std::string& condition, int seconds) {
    for (int i = 0; i < seconds * 10; ++i) {
      if (evaluate(condition) == true) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
  }
  /// Types text into the focused element, key by key.
  void type(const std::string& text) {
    for (char c : text) {
      const std::string s(1, c);
      call("Input.dispatchKeyEvent", {{"type", "keyDown"}, {"text", s}});
      call("Input.dispatchKeyEvent", {{"type", "keyUp"}});
    }
  }
  /// Clicks the middle of the element a CSS selector finds.
  void click(const std::string& selector) {
    const auto box = evaluate("(() => { const e = document.querySelector('" + selector +
                              "'); e.scrollIntoView({block: 'center'}); const r = e.getBoundingClientRect(); "
                              "return [r.x + r.width / 2, r.y + r.height / 2]; })()");
    const double x = box[0], y = box[1];
    for (const char* type : {"mousePressed", "mouseReleased"})
      call("Input.dispatchMouseEvent", {{"type", type}, {"x", x}, {"y", y}, {"button", "left"}, {"clickCount", 1}});
  }
  /// Console errors, uncaught exceptions and error log entries seen so far.
  const std::vector<std::string>& errors() const { return errors_; }

 private:
  using Ws = boost::beast::websocket::stream<boost::asio::ip::tcp::socket>;
  void noteEvent(const nlohmann::json& m) {
    const std::string method = m.value("method", "");
    if (method == "Runtime.exceptionThrown") errors_.push_back("exception: " + m["params"]["exceptionDetails"].dump());
    if (method == "Runtime.consoleAPICalled" && m["params"].value("type", "") == "error")
      errors_.push_back("console.error: " + m["params"]["args"].dump());
    if (method == "Log.entryAdded" && m["params"]["entry"].value("level", "") == "error")
      errors_.push_back("log: " + m["params"]["entry"].value("text", "") + " " + m["params"]["entry"].value("url", ""));
  }
  std::filesystem::path profile_;
  pid_t pid_ = -1;
  boost::asio::io_context ioc_;
  std::unique_ptr<Ws> ws_;
  int nextId_ = 0;
  std::vector<std::string> errors_;
};

}  // namespace thead::test
