// thead serve --model M [--bind A] [--port P] [--token-file F] [--workers N]: synthesis over HTTP
// (core/service): POST /v1/synth, GET /v1/model, /v1/health, /v1/idle.mp4, /metrics, and the web
// page at /. SIGTERM or SIGINT drains (every accepted request answered) and stops.
#include <csignal>
#include <cstdio>
#include <filesystem>

#include <pthread.h>

#include "Commands.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/service/HttpServer.h"

namespace thead::app {

namespace {

struct ServeArgs {
  std::string model, tokenFile, portFile;
  core::ServiceOptions service;
  core::HttpServerOptions http;
};

std::string readToken(const std::string& file) {
  const std::string token(core::trim(core::readTextFile(file).utf8));
  if (token.empty()) throw core::DataError(file + " holds no token (one line: the bearer token)");
  if (token.find_first_of(" \t\r\n") != std::string::npos)
    throw core::DataError(file + ": the token must be one word on one line");
  return token;
}

int runServe(ServeArgs& a) {
  if (!a.tokenFile.empty()) a.http.token = readToken(a.tokenFile);
  std::string why;
  if (!a.service.isValid(&why) || !a.http.isValid(&why)) throw core::DataError(why);
  // Every thread made from here on inherits the blocked signals; this one waits for them.
  sigset_t stopSignals;
  sigemptyset(&stopSignals);
  sigaddset(&stopSignals, SIGTERM);
  sigaddset(&stopSignals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stopSignals, nullptr);

  const std::filesystem::path model = a.model;
  std::printf("opening %s for %d worker(s) and rendering the idle clip...\n", a.model.c_str(), a.service.workers);
  std::fflush(stdout);
  core::SynthService service([model] { return openTalkingHead(model); }, a.service);
  core::HttpServer server(service, a.http);
  const std::string url = "http://" +
                          (a.http.bind.find(':') != std::string::npos ? "[" + a.http.bind + "]" : a.http.bind) + ":" +
                          std::to_string(server.port()) + "/";
  std::printf("serving %s at %s (%d worker(s), queue %d, texts up to %zu characters, jobs up to %s s)\n",
              a.model.c_str(), url.c_str(), a.service.workers, a.service.queueLength, a.service.maxTextChars,
              core::formatShortest(a.service.jobTimeoutSeconds).c_str());
  if (!a.http.token.empty())
    std::printf("API requests need \"Authorization: Bearer\" with the token of %s\n", a.tokenFile.c_str());
  if (!core::isLoopbackAddress(a.http.bind))
    std::printf("listening beyond this machine (%s): only requests with the token are served\n", a.http.bind.c_str());
  if (!a.portFile.empty()) core::writeTextFile(a.portFile, std::to_string(server.port()) + "\n");
  std::fflush(stdout);

  int signal = 0;
  sigwait(&stopSignals, &signal);
  std::printf("%s: draining (answering the %d queued and %d running request(s)), then stopping\n",
              signal == SIGTERM ? "SIGTERM" : "SIGINT", service.counts().queued, service.counts().running);
  std::fflush(stdout);
  server.stop();
  const core::ServiceCounts c = service.counts();
  std::printf("stopped: %lld replies, %lld refused (queue full), %lld failed, %lld cancelled, %lld timed out\n",
              static_cast<long long>(c.completed), static_cast<long long>(c.rejected), static_cast<long long>(c.failed),
              static_cast<long long>(c.cancelled), static_cast<long long>(c.timedOut));
  return 0;
}

}  // namespace

void addServeCommand(CLI::App& app, CommandRun& run) {
  auto a = std::make_shared<ServeArgs>();
  CLI::App* s = app.add_subcommand(
      "serve", "Serve synthesis over HTTP: POST /v1/synth, GET /v1/model, /v1/health, /metrics, a web page at /");
  s->add_option("--model", a->model, "talent model folder (thead build-db)")->required();
  s->add_option("--bind", a->http.bind, "address to listen on (default 127.0.0.1; any other needs --token-file)");
  s->add_option("--port", a->http.port, "port (default 8080; 0: any free port)")->check(CLI::Range(0, 65535));
  s->add_option("--token-file", a->tokenFile, "file holding the bearer token API requests must carry");
  s->add_option("--port-file", a->portFile, "write the port listened on to this file once serving");
  s->add_option("--workers", a->service.workers, "requests rendered at once, each with its own open model (default 1)")
      ->check(CLI::Range(1, 64));
  s->add_option("--queue", a->service.queueLength, "requests that may wait beyond those running (default 8; more: 429)")
      ->check(CLI::Range(0, 10000));
  s->add_option("--timeout", a->service.jobTimeoutSeconds,
                "seconds a request may render before it is stopped (default 120)")
      ->check(CLI::PositiveNumber);
  s->add_option("--max-text", a->service.maxTextChars, "longest text taken, in characters (default 2000)")
      ->check(CLI::Range(1, 1000000));
  s->add_option("--max-request", a->http.maxRequestBytes, "largest request body, bytes (default 65536)")
      ->check(CLI::Range(1024, 64 * 1024 * 1024));
  s->add_option("--max-connections", a->http.maxConnections, "connections served at once (default 128; more: 503)")
      ->check(CLI::Range(1, 100000));
  s->add_option("--crf", a->service.crf, "H.264 quality of the replies (default 23)")->check(CLI::Range(0, 51));
  s->callback([a, &run] { run = [a] { return runServe(*a); }; });
}

}  // namespace thead::app
