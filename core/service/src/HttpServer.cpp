// `thead serve`'s HTTP side: a listening socket polled by one thread, a thread per connection
// reading requests with Boost.Beast over FdStream, the routes of HttpServer.h.
#include "thead/service/HttpServer.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <sstream>

#include <arpa/inet.h>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/http.hpp>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "FdStream.h"
#include "thead/base/Error.h"

namespace thead::core {

extern const std::string_view kServeIndexHtml;

namespace http = boost::beast::http;
using Request = http::request<http::string_body>;
using Response = http::response<http::string_body>;
using Clock = std::chrono::steady_clock;

namespace {

/// The listening socket, IPv4 or IPv6 by the address's form.
int listenOn(const std::string& bindAddress, int port) {
  const std::string address = bindAddress == "localhost" ? "127.0.0.1" : bindAddress;
  sockaddr_storage storage{};
  socklen_t length = 0;
  int family = AF_INET;
  auto* v4 = reinterpret_cast<sockaddr_in*>(&storage);
  auto* v6 = reinterpret_cast<sockaddr_in6*>(&storage);
  if (::inet_pton(AF_INET, address.c_str(), &v4->sin_addr) == 1) {
    v4->sin_family = AF_INET;
    v4->sin_port = htons(static_cast<uint16_t>(port));
    length = sizeof(sockaddr_in);
  } else if (::inet_pton(AF_INET6, address.c_str(), &v6->sin6_addr) == 1) {
    family = AF_INET6;
    v6->sin6_family = AF_INET6;
    v6->sin6_port = htons(static_cast<uint16_t>(port));
    length = sizeof(sockaddr_in6);
  } else {
    throw DataError("--bind \"" + bindAddress + "\" is not an IP address (say 127.0.0.1, ::1 or 0.0.0.0)");
  }
  const int fd = ::socket(family, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw IoError(std::string("cannot make a socket: ") + std::strerror(errno));
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&storage), length) != 0 || ::listen(fd, 128) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    throw IoError("cannot listen on " + bindAddress + ":" + std::to_string(port) + ": " + why +
                  (why.find("in use") != std::string::npos ? " (another server? choose another --port)" : ""));
  }
  return fd;
}

int boundPort(int fd) {
  sockaddr_storage s{};
  socklen_t n = sizeof s;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&s), &n);
  if (s.ss_family == AF_INET6) return ntohs(reinterpret_cast<sockaddr_in6*>(&s)->sin6_port);
  return ntohs(reinterpret_cast<sockaddr_in*>(&s)->sin_port);
}

Response jsonResponse(const Request& rq, int status, std::string body) {
  Response r{static_cast<http::status>(status), rq.version()};
  r.set(http::field::content_type, "application/json");
  r.set(http::field::cache_control, "no-store");
  r.body() = std::move(body);
  return r;
}

Response errorResponse(const Request& rq, const ServiceError& e) { return jsonResponse(rq, e.status, e.json()); }

/// Equal without telling by its time how much of the token was right.
bool sameToken(const std::string& a, const std::string& b) {
  unsigned diff = a.size() == b.size() ? 0 : 1;
  for (size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned>(a[i] ^ (i < b.size() ? b[i] : 0));
  return diff == 0;
}

/// The routes counted in the request metrics (others count as "other").
std::string routeName(const std::string& target) {
  const std::string path = target.substr(0, target.find('?'));
  for (const char* r : {"/", "/v1/synth", "/v1/model", "/v1/health", "/v1/idle.mp4", "/metrics"})
    if (path == r) return path;
  return "other";
}

}  // namespace

struct HttpServer::Impl {
  int listenFd = -1;
  std::mutex doneMutex;
  std::condition_variable allClosed;
};

bool isLoopbackAddress(const std::string& address) {
  return address == "localhost" || address == "::1" || address.rfind("127.", 0) == 0;
}

bool HttpServerOptions::isValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (port < 0 || port > 65535) return fail("--port must be 0-65535 (0: any free port)");
  if (!isLoopbackAddress(bind) && token.empty())
    return fail("binding " + bind + " serves other machines: give a bearer token (--token-file F), or bind 127.0.0.1");
  if (maxRequestBytes < 1024) return fail("the request size limit must be at least 1024 bytes");
  if (maxConnections < 1) return fail("the connection limit must be at least 1");
  if (!(idleSeconds > 0)) return fail("the idle time must be positive (seconds)");
  return true;
}

HttpServer::HttpServer(SynthService& service, HttpServerOptions options)
    : service_(service), options_(std::move(options)), impl_(std::make_unique<Impl>()) {
  std::string why;
  if (!options_.isValid(&why)) throw DataError(why);
  impl_->listenFd = listenOn(options_.bind, options_.port);
  port_ = boundPort(impl_->listenFd);
  acceptor_ = std::thread([this] { acceptLoop(); });
}

HttpServer::~HttpServer() { stop(); }

void HttpServer::stop() {
  if (stopping_.exchange(true)) return;
  if (acceptor_.joinable()) acceptor_.join();
  ::close(impl_->listenFd);
  service_.drain();
  std::unique_lock<std::mutex> lock(impl_->doneMutex);
  impl_->allClosed.wait(lock, [&] { return connections_.load() == 0; });
}

void HttpServer::acceptLoop() {
  while (!stopping_.load()) {
    pollfd p{impl_->listenFd, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    const int fd = ::accept4(impl_->listenFd, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) continue;
    if (connections_.load() >= options_.maxConnections) {
      static const char kBusy[] =
          "HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/json\r\nRetry-After: 1\r\n"
          "Connection: close\r\nContent-Length: 95\r\n\r\n"
          "{\"error\":{\"code\":\"too_many_connections\",\"message\":\"the server is busy; retry\",\"status\":503}}";
      [[maybe_unused]] auto sent = ::send(fd, kBusy, sizeof kBusy - 1, MSG_NOSIGNAL);
      ::close(fd);
      countRequest("other", 503);
      continue;
    }
    ++connections_;
    std::thread([this, fd] {
      try {
        serveConnection(fd);
      } catch (...) {
        // a connection's failure ends that connection only
      }
      std::lock_guard<std::mutex> lock(impl_->doneMutex);
      --connections_;
      impl_->allClosed.notify_all();
    }).detach();
  }
}

void HttpServer::countRequest(const std::string& path, int status) {
  std::lock_guard<std::mutex> lock(countsMutex_);
  ++requestCounts_[{path, status}];
}

std::string HttpServer::requestCounterLines() const {
  std::lock_guard<std::mutex> lock(countsMutex_);
  std::ostringstream s;
  for (const auto& [key, n] : requestCounts_)
    s << "thead_http_requests_total{path=\"" << key.first << "\",status=\"" << key.second << "\"} " << n << '\n';
  return s.str();
}

namespace {

/// What the synth route needs of its connection: whether the client is still there.
Response synthRoute(SynthService& service, const Request& rq, FdStream& stream, Clock::time_point arrived,
                    bool& clientGone) {
  SynthRequest request;
  try {
    request = parseSynthRequest(rq.body(), service.options());
  } catch (const RequestError& e) {
    return errorResponse(rq, e.error());
  }
  std::shared_ptr<SynthJob> job = service.submit(std::move(request));
  if (!job) {
    if (service.draining())
      return errorResponse(rq, {503, "draining", "the server is stopping; send the request to another one"});
    const ServiceCounts c = service.counts();
    const double wait =
        std::max(1.0, std::ceil(service.latencyQuantile(0.5) * (c.queued + 1) / service.options().workers));
    Response r = errorResponse(rq, {429, "queue_full",
                                    "the server's queue is full (" + std::to_string(service.options().queueLength) +
                                        " waiting); retry after the time in Retry-After"});
    r.set(http::field::retry_after, std::to_string(static_cast<int>(wait)));
    return r;
  }
  while (!job->waitFor(std::chrono::milliseconds(100)))
    if (!job->cancelled() && stream.peerGone()) job->cancel();
  clientGone = job->cancelled() && stream.peerGone();
  const SynthReply& reply = job->reply();
  if (reply.error) return errorResponse(rq, *reply.error);
  Response r{http::status::ok, rq.version()};
  r.set(http::field::content_type, reply.contentType);
  r.set(http::field::cache_control, "no-store");
  r.set("X-Thead-Audio-Seconds", std::to_string(reply.audioSeconds));
  r.set("X-Thead-Frames", std::to_string(reply.frames));
  r.body() = reply.body;
  service.recordLatency(std::chrono::duration<double>(Clock::now() - arrived).count());
  return r;
}

}  // namespace

/// The routes of HttpServer.h.
struct HttpRoutes {
  static Response route(HttpServer& server, const Request& rq, FdStream& stream, Clock::time_point arrived,
                        bool& clientGone);
};

void HttpServer::serveConnection(int fd) {
  FdStream stream(fd, std::chrono::milliseconds(static_cast<int64_t>(options_.idleSeconds * 1000)), stopping_);
  boost::beast::flat_buffer buffer;
  for (;;) {
    http::request_parser<http::string_body> parser;
    parser.body_limit(options_.maxRequestBytes);
    parser.header_limit(16 * 1024);
    boost::system::error_code ec;
    stream.setBetweenRequests(true);
    http::read_header(stream, buffer, parser, ec);
    stream.setBetweenRequests(false);
    // closed, idle too long, the server stopping, or not HTTP; a declared body past the limit
    // is answered below
    if (ec && ec != http::error::body_limit) return;
    const Clock::time_point arrived = Clock::now();
    if (!ec) http::read(stream, buffer, parser, ec);
    Request rq = parser.release();
    Response r;
    bool clientGone = false;
    const std::string route = routeName(std::string(rq.target()));
    if (ec == http::error::body_limit) {
      r = errorResponse(
          rq, {413, "too_large",
               "the request body is larger than the server's " + std::to_string(options_.maxRequestBytes) + " bytes"});
      r.keep_alive(false);
    } else if (ec) {
      return;
    } else {
      r = HttpRoutes::route(*this, rq, stream, arrived, clientGone);
      r.keep_alive(rq.keep_alive() && !stopping_.load());
    }
    countRequest(route, r.result_int());
    if (clientGone) return;
    r.set(http::field::server, "thead-serve");
    r.prepare_payload();
    http::write(stream, r, ec);
    if (!ec && r.result_int() == 413) stream.lingerAndClose();
    if (ec || !r.keep_alive()) return;
  }
}

Response HttpRoutes::route(HttpServer& server, const Request& rq, FdStream& stream, Clock::time_point arrived,
                           bool& clientGone) {
  SynthService& service_ = server.service_;
  const HttpServerOptions& options_ = server.options_;
  const std::string path = std::string(rq.target()).substr(0, std::string(rq.target()).find('?'));
  const bool get = rq.method() == http::verb::get;
  auto methodNotAllowed = [&](const char* allowed) {
    Response r = errorResponse(rq, {405, "method", path + " takes " + allowed});
    r.set(http::field::allow, allowed);
    return r;
  };
  if (path == "/" || path == "/index.html") {
    if (!get) return methodNotAllowed("GET");
    Response r{http::status::ok, rq.version()};
    r.set(http::field::content_type, "text/html; charset=utf-8");
    r.body() = std::string(kServeIndexHtml);
    return r;
  }
  if (path == "/v1/health") {
    if (!get) return methodNotAllowed("GET");
    const ServiceCounts c = service_.counts();
    const bool draining = service_.draining() || server.stopping_.load();
    std::ostringstream s;
    s << "{\"status\":\"" << (draining ? "draining" : "ok") << "\",\"queued\":" << c.queued
      << ",\"running\":" << c.running << ",\"workers\":" << service_.options().workers << "}";
    return jsonResponse(rq, draining ? 503 : 200, s.str());
  }
  if (!options_.token.empty()) {
    const auto auth = rq.find(http::field::authorization);
    const std::string given = auth == rq.end() ? "" : std::string(auth->value());
    if (!sameToken(given, "Bearer " + options_.token)) {
      Response r = errorResponse(rq, {401, "unauthorized", "this server needs \"Authorization: Bearer TOKEN\""});
      r.set(http::field::www_authenticate, "Bearer");
      return r;
    }
  }
  if (path == "/v1/synth") {
    if (rq.method() != http::verb::post) return methodNotAllowed("POST");
    return synthRoute(service_, rq, stream, arrived, clientGone);
  }
  if (path == "/v1/model") {
    if (!get) return methodNotAllowed("GET");
    return jsonResponse(rq, 200, service_.modelJson());
  }
  if (path == "/v1/idle.mp4") {
    if (!get) return methodNotAllowed("GET");
    Response r{http::status::ok, rq.version()};
    r.set(http::field::content_type, "video/mp4");
    r.body() = service_.idleClip();
    return r;
  }
  if (path == "/metrics") {
    if (!get) return methodNotAllowed("GET");
    Response r{http::status::ok, rq.version()};
    r.set(http::field::content_type, "text/plain; version=0.0.4; charset=utf-8");
    r.body() = service_.metricsText(server.requestCounterLines());
    return r;
  }
  return errorResponse(
      rq, {404, "not_found",
           "no such resource: " + path + " (POST /v1/synth, GET /v1/model, /v1/health, /v1/idle.mp4, /metrics, /)"});
}

}  // namespace thead::core
