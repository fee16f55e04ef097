// serve_load: `thead serve` under load on loopback, bounded in count and time. Starts the server
// (a child process, so that its memory is its own), runs C clients that send R synth requests
// between them (50 distinct GRID-like sentences), a 429 retried after its Retry-After, then
// checks every reply: an MP4 whose sound is as long as the request's text spoken by the TTS here,
// and aligned back to that text (PocketSphinx) with its words where the TTS put them. Prints
// latency quantiles, throughput, the server's resident memory as the run goes, and what was lost
// or mixed up (the only thing it fails on).
//
//   serve_load --model M [--clients 50] [--requests 500] [--workers 2] [--queue 64] [--json F]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include "HttpClient.h"
#include "thead/media/Audio.h"
#include "thead/speech/Aligner.h"
#include "thead/speech/Tts.h"

namespace fs = std::filesystem;
using namespace thead::core;
using Clock = std::chrono::steady_clock;

namespace {

/// Distinct sentences of GRID's grammar (command, colour, preposition, letter, digit, adverb), some
/// with more digits after.
std::vector<std::string> sentences(int n) {
  const char* verbs[] = {"bin", "lay", "place", "set"};
  const char* colours[] = {"blue", "green", "red", "white"};
  const char* preps[] = {"at", "by", "in", "with"};
  const char* letters[] = {"A", "B", "C", "D", "F", "G", "H", "J", "K", "L", "M", "N", "P", "Q", "R", "S", "T"};
  const char* digits[] = {"one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "zero"};
  const char* adverbs[] = {"again", "now", "please", "soon"};
  std::mt19937 rng(31);
  std::vector<std::string> out;
  while (static_cast<int>(out.size()) < n) {
    auto pick = [&](const auto& a) { return std::string(a[rng() % (sizeof a / sizeof a[0])]); };
    std::string s = pick(verbs) + " " + pick(colours) + " " + pick(preps) + " " + pick(letters) + " " + pick(digits) +
                    " " + pick(adverbs);
    // 0-4 more digits, so that sentences differ in length too and a reply given to the wrong
    // request shows in its duration
    for (size_t k = 0; k < out.size() % 5; ++k) s += (k == 0 ? ", " : " ") + pick(digits);
    s += ".";
    s[0] = static_cast<char>(std::toupper(s[0]));
    if (std::find(out.begin(), out.end(), s) == out.end()) out.push_back(s);
  }
  return out;
}

long residentKb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(std::lround(q * static_cast<double>(v.size() - 1))))];
}

struct Reply {
  int text = -1;
  int status = 0;
  int retries = 0;
  double seconds = 0;
  std::string body;
};

struct Check {
  bool ok = false;
  double durationError = 0, wordError = 0;
  std::string why;
};

/// The reply's sound against its text: as long as the TTS says it, and its words aligned back
/// where the TTS put them.
Check checkReply(const Reply& r, const TtsResult& expected, const std::string& text, Aligner& aligner,
                 const fs::path& scratch) {
  Check c;
  if (r.status != 200) {
    c.why = "status " + std::to_string(r.status);
    return c;
  }
  {
    std::ofstream out(scratch, std::ios::binary);
    out.write(r.body.data(), static_cast<std::streamsize>(r.body.size()));
  }
  AudioBuffer audio = decodeAudio(scratch);
  c.durationError = std::abs(audio.duration().count() - expected.audio.duration().count());
  constexpr double kDurationTolerance = 0.08;  // s: the AAC's priming and a video frame
  constexpr double kWordTolerance = 0.08;      // s: mean word-start difference
  if (c.durationError > kDurationTolerance) {
    c.why = "duration off by " + std::to_string(c.durationError) + " s";
    return c;
  }
  try {
    const AlignResult a = aligner.align(audio, text);
    const Tier* got = a.timeline.words();
    const Tier* want = expected.timeline.words();
    std::vector<const LabelInterval*> g, w;
    for (const auto& i : got->intervals)
      if (!isSilenceLabel(i.text)) g.push_back(&i);
    for (const auto& i : want->intervals)
      if (!isSilenceLabel(i.text)) w.push_back(&i);
    if (g.size() != w.size()) {
      c.why = "aligned " + std::to_string(g.size()) + " words, the text has " + std::to_string(w.size());
      return c;
    }
    double sum = 0;
    for (size_t i = 0; i < g.size(); ++i) sum += std::abs(g[i]->range.begin.count() - w[i]->range.begin.count());
    c.wordError = g.empty() ? 0 : sum / static_cast<double>(g.size());
    if (c.wordError > kWordTolerance) {
      c.why = "words aligned " + std::to_string(c.wordError) + " s from the TTS's on average";
      return c;
    }
  } catch (const std::exception& e) {
    c.why = std::string("no alignment: ") + e.what();
    return c;
  }
  c.ok = true;
  return c;
}

struct LoadArgs {
  std::string model, theadBin, jsonOut;
  int clients = 50, requests = 500, workers = 2, queue = 64;
};

/// `thead serve` as a child process on a free port; pid 0 when it did not come up.
pid_t startServer(const LoadArgs& a, const fs::path& scratch, int* port) {
  const pid_t server = ::fork();
  if (server == 0) {
    const std::string w = std::to_string(a.workers), q = std::to_string(a.queue), pf = (scratch / "port").string();
    std::freopen((scratch / "server.log").c_str(), "w", stdout);
    ::execl(a.theadBin.c_str(), a.theadBin.c_str(), "serve", "--model", a.model.c_str(), "--port", "0", "--port-file",
            pf.c_str(), "--workers", w.c_str(), "--queue", q.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  *port = 0;
  for (int i = 0; i < 1200 && *port == 0; ++i) {
    std::ifstream in(scratch / "port");
    if (!(in >> *port)) *port = 0;
    if (*port == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (*port == 0) {
    ::kill(server, SIGKILL);
    ::waitpid(server, nullptr, 0);
    return 0;
  }
  return server;
}

struct LoadRun {
  std::vector<Reply> replies;
  double wall = 0;
  std::vector<std::pair<int, long>> memory;  ///< (replies done, the server's resident kB), every 0.25 s
};

/// The clients, each taking the next request until all are sent; a 429 waits its Retry-After.
LoadRun runClients(const LoadArgs& a, int port, pid_t server, const std::vector<std::string>& texts) {
  LoadRun run;
  run.replies.resize(static_cast<size_t>(a.requests));
  std::atomic<int> next{0}, done{0};
  std::atomic<bool> running{true};
  std::thread sampler([&] {
    while (running.load()) {
      run.memory.push_back({done.load(), residentKb(server)});
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
  });
  const auto t0 = Clock::now();
  std::vector<std::thread> pool;
  for (int c = 0; c < a.clients; ++c)
    pool.emplace_back([&] {
      for (int i; (i = next.fetch_add(1)) < a.requests;) {
        Reply& r = run.replies[static_cast<size_t>(i)];
        r.text = i % static_cast<int>(texts.size());
        const std::string body = nlohmann::json{{"text", texts[static_cast<size_t>(r.text)]}}.dump();
        const auto start = Clock::now();
        for (;;) {
          thead::test::HttpResult h = thead::test::httpRequest(port, "POST", "/v1/synth", body);
          r.status = h.status;
          if (h.status != 429 || r.retries >= 100) {
            r.body = std::move(h.body);
            break;
          }
          ++r.retries;
          std::this_thread::sleep_for(std::chrono::seconds(std::max(1, std::atoi(h.header("Retry-After").c_str()))));
        }
        r.seconds = std::chrono::duration<double>(Clock::now() - start).count();
        ++done;
      }
    });
  for (auto& t : pool) t.join();
  run.wall = std::chrono::duration<double>(Clock::now() - t0).count();
  running.store(false);
  sampler.join();
  return run;
}

/// Every reply checked, two aligners at a time.
std::vector<Check> checkReplies(const std::vector<Reply>& replies, const std::vector<std::string>& texts,
                                const std::vector<TtsResult>& expected, const fs::path& scratch) {
  std::vector<Check> checks(replies.size());
  std::atomic<size_t> next{0};
  std::vector<std::thread> checkers;
  for (int k = 0; k < 2; ++k)
    checkers.emplace_back([&, k] {
      Aligner aligner;
      const fs::path file = scratch / ("reply" + std::to_string(k) + ".mp4");
      for (size_t i; (i = next.fetch_add(1)) < replies.size();) {
        const Reply& r = replies[i];
        checks[i] =
            checkReply(r, expected[static_cast<size_t>(r.text)], texts[static_cast<size_t>(r.text)], aligner, file);
      }
    });
  for (auto& t : checkers) t.join();
  return checks;
}

/// The table, the memory and the checks; returns the replies lost or mixed up.
int report(const LoadArgs& a, const LoadRun& run, const std::vector<Check>& checks,
           const std::vector<std::string>& texts, const std::vector<TtsResult>& expected, long startKb, int serverExit,
           const std::string& metrics) {
  std::vector<double> latency;
  int retries = 0, bad = 0;
  double audioSeconds = 0, worstWord = 0, worstDuration = 0;
  for (size_t i = 0; i < run.replies.size(); ++i) {
    const Reply& r = run.replies[i];
    latency.push_back(r.seconds);
    retries += r.retries;
    if (!checks[i].ok && ++bad <= 5)
      std::printf("request %zu (\"%s\"): %s\n", i, texts[static_cast<size_t>(r.text)].c_str(), checks[i].why.c_str());
    audioSeconds += expected[static_cast<size_t>(r.text)].audio.duration().count();
    worstWord = std::max(worstWord, checks[i].wordError);
    worstDuration = std::max(worstDuration, checks[i].durationError);
  }
  long warmKb = startKb, maxKb = startKb, endKb = run.memory.empty() ? startKb : run.memory.back().second;
  for (const auto& [n, kb] : run.memory) {
    if (n <= a.requests / 10) warmKb = std::max(warmKb, kb);
    maxKb = std::max(maxKb, kb);
  }
  std::printf(
      "| clients | requests | workers | wall s | req/s | speech s per s | p50 s | p95 s | p99 s | max s | 429 retried "
      "| lost or mixed up |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  std::printf("| %d | %d | %d | %.1f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %d | %d |\n", a.clients, a.requests,
              a.workers, run.wall, a.requests / run.wall, audioSeconds / run.wall, quantile(latency, 0.5),
              quantile(latency, 0.95), quantile(latency, 0.99), quantile(latency, 1.0), retries, bad);
  std::printf(
      "server resident memory: %.0f MB at start, %.0f MB after the first tenth of the replies, %.0f MB at "
      "the end, %.0f MB at most\n",
      startKb / 1024.0, warmKb / 1024.0, endKb / 1024.0, maxKb / 1024.0);
  std::printf("checks: worst duration difference %.3f s, worst mean word-start difference %.3f s; server exit %d\n",
              worstDuration, worstWord, serverExit);
  if (!a.jsonOut.empty()) {
    nlohmann::json j{{"clients", a.clients},
                     {"requests", a.requests},
                     {"workers", a.workers},
                     {"wall_s", run.wall},
                     {"p50_s", quantile(latency, 0.5)},
                     {"p95_s", quantile(latency, 0.95)},
                     {"p99_s", quantile(latency, 0.99)},
                     {"max_s", quantile(latency, 1.0)},
                     {"retried_429", retries},
                     {"bad", bad},
                     {"rss_start_mb", startKb / 1024.0},
                     {"rss_warm_mb", warmKb / 1024.0},
                     {"rss_end_mb", endKb / 1024.0},
                     {"rss_max_mb", maxKb / 1024.0},
                     {"metrics", metrics}};
    std::ofstream(a.jsonOut) << j.dump(2) << '\n';
  }
  return bad;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"thead serve under load on loopback"};
  LoadArgs a;
  a.theadBin = (fs::path(argv[0]).parent_path() / "thead").string();
  app.add_option("--model", a.model, "talent model folder")->required();
  app.add_option("--thead", a.theadBin, "the thead binary (default: beside this one)");
  app.add_option("--clients", a.clients, "clients at once (default 50)")->check(CLI::Range(1, 200));
  app.add_option("--requests", a.requests, "requests in all (default 500)")->check(CLI::Range(1, 5000));
  app.add_option("--workers", a.workers, "server workers (default 2)")->check(CLI::Range(1, 16));
  app.add_option("--queue", a.queue, "server queue length (default 64)")->check(CLI::Range(0, 10000));
  app.add_option("--json", a.jsonOut, "also write the figures as JSON");
  CLI11_PARSE(app, argc, argv);

  const std::vector<std::string> texts = sentences(50);
  std::vector<TtsResult> expected;
  for (const auto& t : texts) expected.push_back(synthesize(t));
  const fs::path scratch = fs::temp_directory_path() / ("serve-load-" + std::to_string(::getpid()));
  fs::create_directories(scratch);
  int port = 0;
  const pid_t server = startServer(a, scratch, &port);
  if (server == 0) {
    std::fprintf(stderr, "serve_load: the server did not start (see %s)\n", (scratch / "server.log").c_str());
    return 1;
  }
  const long startKb = residentKb(server);
  const LoadRun run = runClients(a, port, server, texts);
  const std::string metrics = thead::test::httpRequest(port, "GET", "/metrics").body;
  ::kill(server, SIGTERM);
  int status = 0;
  ::waitpid(server, &status, 0);
  const int serverExit = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  const std::vector<Check> checks = checkReplies(run.replies, texts, expected, scratch);
  fs::remove_all(scratch);
  const int bad = report(a, run, checks, texts, expected, startKb, serverExit, metrics);
  return bad == 0 && serverExit == 0 ? 0 : 1;
}
