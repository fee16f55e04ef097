#include "thead/talent/RecordTalent.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>

#include <nlohmann/json.hpp>

#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/labels/LabelFormat.h"
#include "thead/media/Audio.h"
#include "thead/media/VideoWriter.h"
#include "thead/model/GenericHead.h"
#include "thead/session/Session.h"
#include "thead/speech/Markup.h"
#include "thead/speech/Tts.h"
#include "thead/talent/Coarticulation.h"
#include "thead/talent/TalentMotion.h"
#include "thead/talent/VirtualTalent.h"

namespace thead::core {
namespace {

const char* kStep = "record";

std::string sentenceId(size_t i) {
  char b[32];
  std::snprintf(b, sizeof b, "t%03zu", i + 1);
  return b;
}

uint64_t mixSeed(uint64_t seed, uint64_t k) {
  SplitMix64 r(seed * 0x9E3779B97F4A7C15ull + k);
  return r.next();
}

}  // namespace

std::vector<std::string> talentSentences(int n, uint64_t seed) {
  std::vector<std::string> out;
  for (std::string& t : sentenceLines(kDemoSentences)) {
    if (static_cast<int>(out.size()) >= n) break;
    out.push_back(std::move(t));
  }
  static const std::vector<std::vector<std::string>> grid{
      {"bin", "lay", "place", "set"},
      {"blue", "green", "red", "white"},
      {"at", "by", "in", "with"},
      {"a", "b", "c", "d", "e", "f", "g", "h", "i", "j", "k", "l", "m",
       "n", "o", "p", "q", "r", "s", "t", "u", "v", "x", "y", "z"},
      {"zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine"},
      {"again", "now", "please", "soon"}};
  SplitMix64 r(seed + 4242);
  while (static_cast<int>(out.size()) < n) {
    std::string s;
    for (const auto& slot : grid) s += (s.empty() ? "" : " ") + slot[r.next() % slot.size()];
    out.push_back(s);
  }
  return out;
}

bool TalentRecordOptions::isValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (fps != 25 && fps != 30 && fps != 60) return fail("the frame rate must be 25, 30 or 60");
  if (width < 64 || height < 64 || width > 4096 || height > 4096 || width % 2 || height % 2)
    return fail("the size must be even, 64..4096 pixels a side");
  if (jobs < 0) return fail("jobs must be 0 (one per core) or more");
  if (crf < 0 || crf > 51) return fail("crf must be 0..51");
  return true;
}

TalentRecordReport recordTalentSession(const std::filesystem::path& dir, const std::vector<std::string>& sentences,
                                       const HeadModel& model, const TalentRecordOptions& o, ProgressSink& progress,
                                       const std::function<void(const BatchFailure&)>& onFailure) {
  std::string why;
  if (!o.isValid(&why)) throw DataError(why);
  if (sentences.empty()) throw DataError("no sentences to record");
  if (auto p = model.problem()) throw DataError("invalid head model: " + *p);

  Session session = Session::openOrCreate(dir, "virtual talent");
  const CameraIntrinsics camera = CameraIntrinsics::talentDefault(o.width, o.height);
  writeCalibration(camera, session.root() / "calibration.json");
  session.calibration() = "calibration.json";
  session.setSyntheticSpeech(true);  // the talent speaks with our TTS voice
  for (size_t i = 0; i < sentences.size(); ++i) {
    std::string id = sentenceId(i);
    if (const Sentence* s = session.find(id)) {
      if (s->transcript != sentences[i])
        throw DataError("the session already has a sentence " + id + " with another text; record into a new folder",
                        ErrorContext::inFile(session.manifestPath()));
      continue;
    }
    Sentence s;
    s.id = id;
    s.video = "video/" + id + ".mp4";
    s.audio = "audio/" + id + ".wav";
    s.transcript = sentences[i];
    s.frameRate = std::to_string(o.fps);
    session.add(std::move(s));
  }
  session.save();
  for (const char* sub : {"video", "audio"}) std::filesystem::create_directories(session.root() / sub);
  std::filesystem::create_directories(session.truthDir());

  const VirtualTalent talent(model, GenericHeadShape{}, TalentAppearance{o.seed}, camera);
  const CoarticulationModel coart;
  TalentRecordReport report;
  std::mutex m;
  std::atomic<int64_t> frames{0};
  std::atomic<int64_t> renderNs{0}, otherNs{0};
  const std::filesystem::path root = session.root();
  const SessionLayout files = session.layout();
  auto work = [&](Sentence& s) -> StepOutcome {
    using clock = std::chrono::steady_clock;
    auto t0 = clock::now();
    size_t index = static_cast<size_t>(std::stoul(s.id.substr(1))) - 1;
    // A sentence recorded as an expression (§3.4.6): neutral, the expression ramped up, held
    // and ramped down, neutral again, in silence.
    const std::optional<ExpressionMarker> expression = expressionSentence(s.transcript);
    TtsResult tts =
        expression
            ? synthesize("\\!si=" +
                         std::to_string(static_cast<int>(std::lround(expression->duration.count() * 1000)) + 600))
            : synthesize(s.transcript);
    std::vector<std::pair<TimeRange, ExpressionMarker>> expressions;
    if (expression) expressions.push_back({TimeRange{Seconds(0.3), Seconds(0.3) + expression->duration}, *expression});
    for (const auto& tm : tts.markers)
      if (auto* e = std::get_if<ExpressionMarker>(&tm.marker.what))
        expressions.push_back({TimeRange{tm.time, tm.time + e->duration}, *e});
    const double duration = tts.audio.duration().count();
    const int64_t n = std::max<int64_t>(1, static_cast<int64_t>(std::ceil(duration * o.fps - 1e-9)));
    std::vector<Seconds> times;
    for (int64_t k = 0; k < n; ++k) times.emplace_back(static_cast<double>(k) / o.fps);
    const Tier* phones = tts.timeline.phones();
    if (!phones) return StepOutcome::failure("TTS gave no phones");
    std::vector<Seconds> accents;
    if (const Tier* tones = tts.timeline.findTier(tts_tiers::kTones))
      for (const auto& p : tones->points)
        if (p.text.find('*') != std::string::npos) accents.push_back(p.time);
    const uint64_t seed = mixSeed(o.seed, index);
    std::vector<MouthShape> mouth = coart.trajectory(*phones, times);
    std::vector<FaceState> states = generateMotion(times, accents, seed);
    for (size_t k = 0; k < states.size(); ++k) states[k].mouth = mouth[k];
    // The talent's mouth expressions: smiles (smile_*), ramped over a third of their time.
    for (const auto& [range, e] : expressions) {
      if (e.part != "mouth" || e.name.rfind("smile", 0) != 0) continue;
      const double len = range.duration().count(), ramp = len / 3;
      for (size_t k = 0; k < states.size(); ++k) {
        const double t = times[k].count() - range.begin.count();
        if (t < 0 || t > len) continue;
        const double x = std::min({1.0, t / ramp, (len - t) / ramp});
        states[k].mouth.smile = e.intensityPercent / 100.0 * (0.5 - 0.5 * std::cos(3.14159265358979 * x));
      }
    }

    FaceTrack track;
    track.pointNames = talent.pointNames();
    auto renderer = makeRenderer(o.renderer, camera);
    {
      std::lock_guard<std::mutex> lock(m);
      report.renderer = renderer->description();
    }
    VideoWriterOptions vo;
    vo.rate = FrameRate{{o.fps, 1}};
    vo.crf = o.crf;
    vo.preset = "veryfast";
    const std::filesystem::path video = root / s.video;
    VideoWriter writer(video, o.width, o.height, vo, &tts.audio);
    int64_t rns = 0;
    for (size_t k = 0; k < states.size(); ++k) {
      auto r0 = clock::now();
      cv::Mat img = talent.render(*renderer, states[k], seed + k);
      rns += std::chrono::duration_cast<std::chrono::nanoseconds>(clock::now() - r0).count();
      writer.write(img);
      FaceFrame f = talent.truth(states[k]);
      f.frame = static_cast<int64_t>(k);
      f.time = times[k].count();
      for (const auto& iv : phones->intervals)
        if (iv.range.begin <= times[k] && times[k] < iv.range.end) f.phoneme = iv.text;
      if (f.phoneme.empty()) f.phoneme = "sil";
      track.frames.push_back(std::move(f));
    }
    writer.finish();
    writeWav(root / s.audio, tts.audio);
    writeFaceTrackCsv(track, files.truthCsv(s.id));
    LabelWriteOptions lw;
    lw.format = LabelFormat::Thesis;
    writeLabels(tts.timeline, root / SessionLayout::truthLabelsFile(s.id), lw);
    // The talent spoke to the TTS timing, so those labels are exact; `thead session label`
    // replaces them with the aligner's when that is what is to be tested.
    s.labels = SessionLayout::truthLabelsFile(s.id);
    s.frames = n;
    s.frameRate = std::to_string(o.fps);
    s.duration = static_cast<double>(n) / o.fps;
    frames += n;
    renderNs += rns;
    otherNs += std::chrono::duration_cast<std::chrono::nanoseconds>(clock::now() - t0).count() - rns;
    return StepOutcome::success(std::to_string(n) + " frames");
  };
  BatchOptions bo;
  bo.jobs = o.jobs;
  report.batch = runBatch(session, kStep, work, bo, progress, onFailure);
  report.frames = frames.load();
  report.renderSeconds = renderNs.load() * 1e-9;
  report.encodeSeconds = otherNs.load() * 1e-9;
  return report;
}

}  // namespace thead::core
