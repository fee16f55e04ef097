// The synthesis service: a bounded queue, workers with their own read-only talking heads, the
// replies (MP4, or the animation script with its audio) and the counters /metrics reports.
#include "thead/service/SynthService.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <unistd.h>

#include "Base64.h"
#include "ServiceUtil.h"
#include "thead/base/Text.h"
#include "thead/media/Audio.h"
#include "thead/media/Remux.h"
#include "thead/player/Synthesize.h"
#include "thead/service/HelpDesk.h"

namespace thead::core {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

/// A job's progress: cancelled when its client went away or its time ran out.
class JobProgress final : public ProgressSink {
 public:
  JobProgress(const SynthJob& job, Clock::time_point deadline) : job_(job), deadline_(deadline) {}
  void report(double, std::string_view) override {}
  bool cancelRequested() const override { return job_.cancelled() || timedOut(); }
  bool timedOut() const { return Clock::now() > deadline_; }

 private:
  const SynthJob& job_;
  Clock::time_point deadline_;
};

/// A folder of its own for one job's files, removed when it goes.
struct JobFolder {
  fs::path path;
  JobFolder() {
    static std::atomic<int64_t> next{0};
    path = fs::temp_directory_path() /
           ("thead-serve-" + std::to_string(::getpid()) + "-" + std::to_string(next.fetch_add(1)));
    fs::create_directories(path);
  }
  ~JobFolder() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

using service_util::readWhole;

SynthesisOptions synthesisOptions(const SynthRequest& r, const ServiceOptions& o) {
  SynthesisOptions s;
  s.renderer = *headRendererFromName(r.renderer);
  s.tts.voice = *ttsVoiceFromName(r.voice);
  s.seed = r.seed;
  s.video.crf = o.crf;
  s.video.preset = "veryfast";  // a reply is watched once: speed over size
  return s;
}

/// Characters (code points) of a valid UTF-8 string.
size_t utf8Length(std::string_view s) {
  return static_cast<size_t>(std::count_if(s.begin(), s.end(), [](char c) { return (c & 0xC0) != 0x80; }));
}

/// Seconds the idle clip may take to render at start.
constexpr double kIdleClipTimeoutSeconds = 300;

ServiceError stoppedError(const JobProgress& progress, double timeoutSeconds) {
  if (progress.timedOut())
    return {504, "timeout",
            "the synthesis took longer than the server's " + formatShortest(timeoutSeconds) +
                " s limit; send a shorter text"};
  return {499, "cancelled", "the client closed the connection; the job was cancelled"};
}

}  // namespace

std::string ServiceError::json() const {
  return nlohmann::json{{"error", {{"code", code}, {"message", message}, {"status", status}}}}.dump();
}

bool ServiceOptions::isValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (workers < 1 || workers > 64) return fail("workers must be 1-64");
  if (queueLength < 0 || queueLength > 10000) return fail("the queue length must be 0-10000");
  if (!(jobTimeoutSeconds > 0)) return fail("the job timeout must be positive (seconds)");
  if (maxTextChars < 1 || maxTextChars > 1000000) return fail("the text limit must be 1-1000000 characters");
  if (!(idleSeconds >= 1 && idleSeconds <= 60)) return fail("the idle clip must be 1-60 s");
  if (crf < 0 || crf > 51) return fail("crf must be 0-51");
  return true;
}

void SynthJob::finish(SynthReply reply) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    reply_ = std::move(reply);
    finished_ = true;
  }
  done_.notify_all();
}

bool SynthJob::waitFor(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  return done_.wait_for(lock, timeout, [&] { return finished_; });
}

SynthService::SynthService(std::function<TalkingHead()> openHead, ServiceOptions options)
    : options_(std::move(options)) {
  std::string why;
  if (!options_.isValid(&why)) throw DataError(why);
  for (int i = 0; i < options_.workers; ++i) heads_.push_back(std::make_unique<TalkingHead>(openHead()));
  fingerprint_ = modelFingerprint(heads_.front()->database().dir());
  idleClip_ = renderIdleClip();
  latencies_.reserve(kLatencyWindow);
  for (int i = 0; i < options_.workers; ++i) workers_.emplace_back([this, i] { workerLoop(i); });
}

SynthService::~SynthService() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    for (auto& j : queue_) j->cancel();
  }
  wake_.notify_all();
  for (auto& t : workers_) t.join();
  for (auto& j : queue_) j->finish({"", "", ServiceError{503, "stopping", "the server is stopping"}});
}

const TalkingHead& SynthService::head() const { return *heads_.front(); }

std::string SynthService::modelJson() const {
  const TalkingHead& h = head();
  nlohmann::json expressions = nlohmann::json::array();
  for (const auto& e : h.expressions()) expressions.push_back({{"part", e.segment.part}, {"name", e.segment.name}});
  const auto sentences = h.database().sentences();
  nlohmann::json j{{"name", h.database().dir().filename().string()},
                   {"fps", SynthesisOptions{}.fps},
                   {"recorded_fps", sentences.empty() ? 0.0 : sentences.front().fps},
                   {"width", h.camera().width},
                   {"height", h.camera().height},
                   {"frames", h.frames().size()},
                   {"expressions", expressions},
                   {"voices", {"kal16", "slt", "rms", "awb"}},
                   {"renderers", h.hasBaseFace() ? nlohmann::json{"2.5d", "3d"} : nlohmann::json{"3d"}},
                   {"formats", {"mp4", "script", "params"}},
                   {"fingerprint", fingerprint_},
                   {"max_text_chars", options_.maxTextChars}};
  return j.dump();
}

std::string SynthService::renderIdleClip() {
  SynthRequest r;
  r.text = "\\!si=" + std::to_string(static_cast<int>(std::lround(options_.idleSeconds * 1000)));
  if (!head().hasBaseFace()) r.renderer = "3d";
  SynthJob job(r);
  SynthReply reply = render(0, job, kIdleClipTimeoutSeconds);
  if (reply.error) throw DataError("cannot render the idle clip: " + reply.error->message);
  return reply.body;
}

std::shared_ptr<SynthJob> SynthService::submit(SynthRequest request) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (draining_.load() || stopping_ || static_cast<int>(queue_.size()) >= options_.queueLength + idleWorkers()) {
    ++counts_.rejected;
    return nullptr;
  }
  auto job = std::make_shared<SynthJob>(std::move(request));
  queue_.push_back(job);
  ++counts_.accepted;
  counts_.queued = static_cast<int>(queue_.size());
  wake_.notify_one();
  return job;
}

int SynthService::idleWorkers() const { return options_.workers - counts_.running; }

void SynthService::drain() {
  draining_.store(true);
  std::unique_lock<std::mutex> lock(mutex_);
  idle_.wait(lock, [&] { return queue_.empty() && counts_.running == 0; });
}

void SynthService::workerLoop(int index) {
  for (;;) {
    std::shared_ptr<SynthJob> job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      job = queue_.front();
      queue_.erase(queue_.begin());
      counts_.queued = static_cast<int>(queue_.size());
      ++counts_.running;
    }
    SynthReply reply = render(index, *job, options_.jobTimeoutSeconds);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      --counts_.running;
      if (!reply.error)
        ++counts_.completed;
      else if (reply.error->code == "cancelled")
        ++counts_.cancelled;
      else if (reply.error->code == "timeout")
        ++counts_.timedOut;
      else
        ++counts_.failed;
    }
    job->finish(std::move(reply));
    idle_.notify_all();
  }
}

SynthReply SynthService::render(int index, const SynthJob& job, double timeoutSeconds) {
  const TalkingHead& head = *heads_[index];
  JobProgress progress(job, Clock::now() + std::chrono::milliseconds(static_cast<int64_t>(timeoutSeconds * 1000)));
  SynthReply reply;
  if (progress.cancelRequested()) {
    reply.error = stoppedError(progress, timeoutSeconds);
    return reply;
  }
  try {
    const SynthesisOptions o = synthesisOptions(job.request(), options_);
    const SpeechInput input = SpeechInput::fromText(job.request().text);
    JobFolder folder;
    if (job.request().format == SynthFormat::Mp4) {
      const SynthesisReport r = synthesizeVideo(head, input, o, folder.path / "reply.mp4", progress);
      if (r.cancelled) {
        reply.error = stoppedError(progress, timeoutSeconds);
        return reply;
      }
      reply.contentType = "video/mp4";
      reply.body = readWhole(folder.path / "reply.mp4");
      reply.audioSeconds = r.duration.count();
      reply.frames = static_cast<int>(r.frames);
      return reply;
    }
    const AnimationPlan plan = planAnimation(head, input, o, &progress);
    if (plan.cancelled) {
      reply.error = stoppedError(progress, timeoutSeconds);
      return reply;
    }
    reply.contentType = "application/json";
    if (job.request().format == SynthFormat::Params) {
      writeOpus(folder.path / "speech.opus", plan.audio);
      reply.body = animationParamsJson(plan, fingerprint_, base64Encode(readWhole(folder.path / "speech.opus")));
    } else {
      writeAnimationScript(plan, head, folder.path / "script.json");
      writeWav(folder.path / "speech.wav", plan.audio);
      nlohmann::json body{
          {"script", nlohmann::json::parse(readWhole(folder.path / "script.json"))},
          {"audio",
           {{"format", "wav"}, {"encoding", "base64"}, {"data", base64Encode(readWhole(folder.path / "speech.wav"))}}}};
      reply.body = body.dump();
    }
    reply.audioSeconds = plan.audio.duration().count();
    reply.frames = static_cast<int>(plan.frames.size());
  } catch (const DataError& e) {
    reply.error = ServiceError{400, "bad_text", e.what()};
  } catch (const std::exception& e) {
    reply.error = ServiceError{500, "internal", std::string("the synthesis failed: ") + e.what()};
  }
  return reply;
}

ServiceCounts SynthService::counts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counts_;
}

void SynthService::recordLatency(double seconds) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (latencies_.size() < kLatencyWindow)
    latencies_.push_back(seconds);
  else
    latencies_[latencyNext_] = seconds;
  latencyNext_ = (latencyNext_ + 1) % kLatencyWindow;
  latencySum_ += seconds;
  ++latencyCount_;
}

namespace {

/// The q quantile (nearest rank) of sorted values; 0 without any.
double sortedQuantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0;
  const size_t last = sorted.size() - 1;
  return sorted[std::min(last, static_cast<size_t>(std::floor(q * static_cast<double>(last) + 0.5)))];
}

}  // namespace

std::vector<double> SynthService::sortedLatencies() const {
  std::vector<double> v;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    v = latencies_;
  }
  std::sort(v.begin(), v.end());
  return v;
}

double SynthService::latencyQuantile(double q) const { return sortedQuantile(sortedLatencies(), q); }

std::string SynthService::metricsText(const std::string& requestLines) const {
  const ServiceCounts c = counts();
  double sum;
  int64_t count;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    sum = latencySum_;
    count = latencyCount_;
  }
  std::ostringstream m;
  m << "# HELP thead_http_requests_total HTTP requests answered, by path and status.\n"
       "# TYPE thead_http_requests_total counter\n"
    << requestLines;
  auto counter = [&](const char* name, const char* help, int64_t v) {
    m << "# HELP " << name << ' ' << help << "\n# TYPE " << name << " counter\n" << name << ' ' << v << '\n';
  };
  auto gauge = [&](const char* name, const char* help, double v) {
    m << "# HELP " << name << ' ' << help << "\n# TYPE " << name << " gauge\n" << name << ' ' << v << '\n';
  };
  counter("thead_synth_accepted_total", "Synth requests queued.", c.accepted);
  counter("thead_synth_rejected_total", "Synth requests refused because the queue was full or the server draining.",
          c.rejected);
  counter("thead_synth_completed_total", "Synth jobs that sent their reply.", c.completed);
  counter("thead_synth_failed_total", "Synth jobs that failed (bad text, internal error).", c.failed);
  counter("thead_synth_cancelled_total", "Synth jobs cancelled because their client went away.", c.cancelled);
  counter("thead_synth_timeout_total", "Synth jobs stopped at the job time limit.", c.timedOut);
  gauge("thead_queue_length", "Synth jobs waiting for a worker.", c.queued);
  gauge("thead_queue_capacity", "Synth jobs that may wait beyond the idle workers.", options_.queueLength);
  gauge("thead_jobs_running", "Synth jobs being rendered.", c.running);
  gauge("thead_workers", "Synthesis workers.", options_.workers);
  m << "# HELP thead_synth_latency_seconds Time from a synth request's arrival to its reply (the last "
    << kLatencyWindow << " requests).\n# TYPE thead_synth_latency_seconds summary\n";
  const std::vector<double> sorted = sortedLatencies();
  for (double q : {0.5, 0.9, 0.95, 0.99})
    m << "thead_synth_latency_seconds{quantile=\"" << q << "\"} " << sortedQuantile(sorted, q) << '\n';
  m << "thead_synth_latency_seconds_sum " << sum << "\nthead_synth_latency_seconds_count " << count << '\n';
  return m.str();
}

SynthRequest parseSynthRequest(std::string_view body, const ServiceOptions& options) {
  auto bad = [](std::string code, std::string message, int status = 400) {
    throw RequestError(ServiceError{status, std::move(code), std::move(message)});
  };
  nlohmann::json j = nlohmann::json::parse(body, nullptr, false);
  if (j.is_discarded()) bad("bad_json", "the body is not JSON; send {\"text\": \"...\"}");
  if (!j.is_object()) bad("bad_json", "the body must be a JSON object: {\"text\": \"...\"}");
  SynthRequest r;
  auto text = j.find("text");
  if (text == j.end() || !text->is_string()) bad("no_text", "say what to synthesize: \"text\" (a string) is missing");
  r.text = text->get<std::string>();
  if (trim(r.text).empty()) bad("no_text", "\"text\" is empty");
  if (!isValidUtf8(r.text)) bad("bad_text", "\"text\" is not valid UTF-8");
  if (utf8Length(r.text) > options.maxTextChars)
    bad("text_too_long",
        "\"text\" has " + std::to_string(utf8Length(r.text)) + " characters; this server takes at most " +
            std::to_string(options.maxTextChars),
        413);
  auto stringField = [&](const char* name, std::string& out) {
    auto f = j.find(name);
    if (f == j.end()) return;
    if (!f->is_string()) bad("bad_field", std::string("\"") + name + "\" must be a string");
    out = f->get<std::string>();
  };
  stringField("voice", r.voice);
  if (!ttsVoiceFromName(r.voice)) bad("bad_voice", "unknown voice \"" + r.voice + "\" (kal16, slt, rms, awb)");
  stringField("renderer", r.renderer);
  if (!headRendererFromName(r.renderer)) bad("bad_renderer", "\"renderer\" must be 2.5d or 3d");
  std::string format = "mp4";
  stringField("format", format);
  if (format == "mp4")
    r.format = SynthFormat::Mp4;
  else if (format == "script")
    r.format = SynthFormat::Script;
  else if (format == "params")
    r.format = SynthFormat::Params;
  else
    bad("bad_format", "\"format\" must be mp4, script or params");
  if (auto s = j.find("seed"); s != j.end()) {
    if (!s->is_number_unsigned()) bad("bad_field", "\"seed\" must be a whole number >= 0");
    r.seed = s->get<uint64_t>();
  }
  for (auto it = j.begin(); it != j.end(); ++it)
    if (it.key() != "text" && it.key() != "voice" && it.key() != "renderer" && it.key() != "format" &&
        it.key() != "seed")
      bad("bad_field", "unknown field \"" + it.key() + "\" (text, voice, renderer, format, seed)");
  return r;
}

}  // namespace thead::core
