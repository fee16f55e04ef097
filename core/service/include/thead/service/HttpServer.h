#pragma once
// `thead serve`: the synthesis service over HTTP/1.1 (Boost.Beast), versioned, JSON errors:
//
//   POST /v1/synth   {"text", "voice", "renderer", "format": "mp4" | "script", "seed"}
//                    -> video/mp4, or the animation script with the audio (WAV, base64) as JSON
//   GET  /v1/model   the model: name, frame rates, size, expressions, voices, renderers
//   GET  /v1/health  {"status": "ok" | "draining", "queued", "running", "workers"}
//   GET  /v1/idle.mp4  the talent silent (blinks, head motion), for a page to loop between replies
//   GET  /metrics    Prometheus text format: requests, queue, latency quantiles
//   GET  /           the web page: type, press Say, the head speaks
//
// Bounded: a connection limit, a request size limit, idle connections closed; a client that
// disconnects while its job waits or renders cancels it. Anything but loopback needs a bearer
// token. stop() drains: no new connections, every accepted job answered, then closed.

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "thead/service/SynthService.h"

namespace thead::core {

struct HttpServerOptions {
  std::string bind = "127.0.0.1";      ///< address to listen on; anything but loopback needs a token
  int port = 8080;                     ///< 0: any free port (HttpServer::port() says which)
  std::string token;                   ///< bearer token the API asks for; empty: none (loopback only)
  size_t maxRequestBytes = 64 * 1024;  ///< larger request bodies are answered 413
  int maxConnections = 128;            ///< more at once are answered 503
  double idleSeconds = 10;             ///< a connection silent this long is closed
  bool isValid(std::string* why = nullptr) const;
};

/// Whether an address is the loopback interface (127.0.0.0/8, ::1, localhost).
bool isLoopbackAddress(const std::string& address);

class HttpServer {
 public:
  /// Listens at once (throws IoError naming the address when it cannot, DataError for invalid
  /// options) and serves in threads of its own until stop().
  HttpServer(SynthService& service, HttpServerOptions options);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  int port() const { return port_; }
  /// Drains and stops: no new connections, the service's jobs all answered, the open
  /// connections closed after their reply. Idempotent.
  void stop();
  /// The request counters in the Prometheus text format (thead_http_requests_total lines).
  std::string requestCounterLines() const;

 private:
  friend struct HttpRoutes;
  struct Impl;
  void acceptLoop();
  void serveConnection(int fd);
  void countRequest(const std::string& path, int status);

  SynthService& service_;
  HttpServerOptions options_;
  std::unique_ptr<Impl> impl_;
  int port_ = 0;
  std::atomic<bool> stopping_{false};
  std::atomic<int> connections_{0};
  std::thread acceptor_;
  mutable std::mutex countsMutex_;
  std::map<std::pair<std::string, int>, int64_t> requestCounts_;
  std::mutex connectionsMutex_;
  std::vector<std::thread> connectionThreads_;
};

}  // namespace thead::core
