#pragma once
// Synthesis as a service (thesis §3.6): requests to say a text are queued, a fixed number of
// workers -- each with its own open talking head, read-only -- render them, and each request
// gets its MP4 (or its animation script with the audio) back. Bounded in every dimension: the
// queue's length, the text's length, each job's time; a request whose client has gone is
// cancelled. No HTTP here: HttpServer.h puts it on the network.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "thead/base/Error.h"
#include "thead/player/TalkingHead.h"

namespace thead::core {

/// What a reply says went wrong: an HTTP status, a short machine-readable code and a sentence
/// saying what to fix.
struct ServiceError {
  int status = 400;
  std::string code;  ///< "bad_json", "text_too_long", "queue_full", "timeout", ...
  std::string message;
  /// {"error": {"code": ..., "message": ...}}
  std::string json() const;
};

/// Thrown by the request readers; carries the reply's error.
class RequestError : public DataError {
 public:
  explicit RequestError(ServiceError e) : DataError(e.message), error_(std::move(e)) {}
  const ServiceError& error() const { return error_; }

 private:
  ServiceError error_;
};

/// mp4: the video; script: the animation script with WAV audio; params: the help-desk agent's
/// compact animation parameters with Opus audio, for a client that holds the model (HelpDesk.h).
enum class SynthFormat { Mp4, Script, Params };

/// POST /v1/synth's body: {"text": ..., "voice": "kal16", "renderer": "2.5d", "format": "mp4",
/// "seed": 1}; only text is required.
struct SynthRequest {
  std::string text;               ///< what to say; TTS markup (\!si=MS, Expr(...)) allowed
  std::string voice = "kal16";    ///< kal16, slt, rms, awb
  std::string renderer = "2.5d";  ///< 2.5d or 3d
  SynthFormat format = SynthFormat::Mp4;
  uint64_t seed = 1;  ///< head motion, blinks, base frames
};

struct ServiceOptions {
  int workers = 1;                 ///< jobs rendered at once, each worker with its own open model
  int queueLength = 8;             ///< jobs waiting beyond those running; more is answered 429
  double jobTimeoutSeconds = 120;  ///< a job running longer is cancelled (504)
  size_t maxTextChars = 2000;      ///< longer texts are refused (413)
  double idleSeconds = 4;          ///< length of the idle clip (blinks, small head motion)
  int crf = 23;                    ///< H.264 quality of the replies
  bool isValid(std::string* why = nullptr) const;
};

/// Reads a synth request's JSON; throws RequestError naming the field to fix.
SynthRequest parseSynthRequest(std::string_view json, const ServiceOptions& options);

/// One request's reply: the bytes with their type, or an error.
struct SynthReply {
  std::string contentType;  ///< video/mp4 or application/json
  std::string body;
  std::optional<ServiceError> error;
  double audioSeconds = 0;  ///< the speech's length
  int frames = 0;
};

/// A queued request: its reply once done, and the cancel its client's going triggers.
class SynthJob {
 public:
  explicit SynthJob(SynthRequest request) : request_(std::move(request)) {}
  const SynthRequest& request() const { return request_; }
  /// Asks the job to stop (its client went away): a queued job is dropped, a running one stops
  /// between frames. Its reply becomes an error (499, "cancelled").
  void cancel() { cancelled_.store(true); }
  bool cancelled() const { return cancelled_.load(); }
  /// Waits at most `timeout` for the reply; true when it is there.
  bool waitFor(std::chrono::milliseconds timeout);
  /// The reply; only after waitFor returned true.
  const SynthReply& reply() const { return reply_; }

 private:
  friend class SynthService;
  void finish(SynthReply reply);
  SynthRequest request_;
  std::atomic<bool> cancelled_{false};
  std::mutex mutex_;
  std::condition_variable done_;
  bool finished_ = false;
  SynthReply reply_;
};

/// What the service has done, for /metrics (Prometheus text format) and /v1/health.
struct ServiceCounts {
  int64_t accepted = 0, rejected = 0, completed = 0, failed = 0, cancelled = 0, timedOut = 0;
  int queued = 0, running = 0;
};

class SynthService {
 public:
  /// openHead opens the read-only model once per worker (the CLI's opens MODEL/head too).
  /// Opens them all here, so a broken model fails at start; throws what openHead throws, or
  /// DataError for invalid options.
  SynthService(std::function<TalkingHead()> openHead, ServiceOptions options);
  ~SynthService();
  SynthService(const SynthService&) = delete;
  SynthService& operator=(const SynthService&) = delete;

  const ServiceOptions& options() const { return options_; }
  /// The first worker's head, for the model's description (read only).
  const TalkingHead& head() const;
  /// GET /v1/model: {"name", "fps", "width", "height", "frames", "expressions", "voices", "renderers"}.
  std::string modelJson() const;
  /// The idle clip (MP4): the talent silent, blinking, the head moving as recorded; rendered
  /// at start.
  const std::string& idleClip() const { return idleClip_; }

  /// Queues a request; nullptr when the queue is full or the service is draining.
  std::shared_ptr<SynthJob> submit(SynthRequest request);
  /// Stops taking requests (submit answers nullptr) and waits until every queued and running
  /// job has its reply.
  void drain();
  bool draining() const { return draining_.load(); }

  ServiceCounts counts() const;
  /// Records the latency of one answered synth request (seconds from its arrival to its reply),
  /// kept for the quantiles of the last kLatencyWindow.
  void recordLatency(double seconds);
  static constexpr size_t kLatencyWindow = 1000;
  /// The latency quantile q (0..1) of the last kLatencyWindow answered requests; 0 without any.
  double latencyQuantile(double q) const;
  /// The counts, queue and latency quantiles in the Prometheus text exposition format (0.0.4);
  /// requestLines: the HTTP layer's request counters, already formatted.
  std::string metricsText(const std::string& requestLines) const;

 private:
  void workerLoop(int index);
  SynthReply render(int index, const SynthJob& job, double timeoutSeconds);
  std::string renderIdleClip();
  int idleWorkers() const;                      ///< workers not rendering (under mutex_)
  std::vector<double> sortedLatencies() const;  ///< the latency window, sorted

  ServiceOptions options_;
  std::vector<std::unique_ptr<TalkingHead>> heads_;
  std::string idleClip_;
  std::string fingerprint_;  ///< modelFingerprint of the served model
  mutable std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::vector<std::shared_ptr<SynthJob>> queue_;
  ServiceCounts counts_;
  std::vector<double> latencies_;
  size_t latencyNext_ = 0;
  double latencySum_ = 0;
  int64_t latencyCount_ = 0;
  std::atomic<bool> draining_{false};
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace thead::core
