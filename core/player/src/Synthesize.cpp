#include "thead/player/Synthesize.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/phonetics/Phoneme.h"
#include "thead/speech/Aligner.h"
#include "thead/speech/FrameAcoustics.h"
#include "thead/speech/Markup.h"

namespace thead::core {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Inserts d of silence at t into the sound and the timeline: items after t move by d, an item
// across t grows by d (a speech phone across t is split around the silence), and the phones
// tier has "sil" over [t, t + d].
void insertSilence(AudioBuffer& audio, LabelTimeline& tl, Seconds t, Seconds d) {
  const int64_t at = std::clamp<int64_t>(std::llround(t.count() * audio.sampleRate), 0, audio.frameCount());
  const int64_t n = std::llround(d.count() * audio.sampleRate);
  audio.samples.insert(audio.samples.begin() + at * audio.channels, static_cast<size_t>(n * audio.channels), 0.0f);
  const Seconds eps(1e-6);
  const Tier* phonesTier = tl.phones();
  for (auto& tier : tl.tiers) {
    const bool phones = &tier == phonesTier;
    std::vector<LabelInterval> out;
    for (auto iv : tier.intervals) {
      if (iv.range.begin >= t - eps) {
        iv.range.begin += d, iv.range.end += d;
        out.push_back(iv);
      } else if (iv.range.end > t + eps) {
        if (phones && !isSilenceLabel(iv.text)) {
          out.push_back({{iv.range.begin, t}, iv.text});
          out.push_back({{t + d, iv.range.end + d}, iv.text});
        } else {
          iv.range.end += d;
          out.push_back(iv);
        }
      } else {
        out.push_back(iv);
      }
    }
    if (phones) {
      // Silence over the inserted time, merged with silences it touches.
      std::vector<LabelInterval> merged;
      bool covered = false;
      for (const auto& iv : out)
        covered |= iv.range.begin <= t + eps && iv.range.end >= t + d - eps && isSilenceLabel(iv.text);
      if (!covered) out.push_back({{t, t + d}, "sil"});
      std::sort(out.begin(), out.end(),
                [](const LabelInterval& a, const LabelInterval& b) { return a.range.begin < b.range.begin; });
      for (const auto& iv : out) {
        if (!merged.empty() && isSilenceLabel(merged.back().text) && isSilenceLabel(iv.text) &&
            iv.range.begin <= merged.back().range.end + eps)
          merged.back().range.end = std::max(merged.back().range.end, iv.range.end);
        else
          merged.push_back(iv);
      }
      out = std::move(merged);
    }
    tier.intervals = std::move(out);
    for (auto& p : tier.points)
      if (p.time >= t - eps) p.time += d;
  }
  tl.extent.end += d;
}

// The frames of an expression segment for a window of n output frames (§3.4.6): ramped up from
// the neutral start to the frame where the feature has gone intensity% of the way to its
// apex, held there, and ramped down the same way; the ramps take at most a third each.
std::vector<int64_t> expressionFrames(const TalkingHead::Expression& x, int n, double fps, int intensityPercent) {
  const auto& f = x.frames;
  auto feature = [&](const ModelFrame& m) {
    const double v = x.segment.part == "mouth" ? m.mouthWidthMm : m.eyeHeightMm;
    return std::isfinite(v) ? v : 0.0;
  };
  size_t apex = 0;
  double peak = 0;
  for (size_t k = 0; k < f.size(); ++k) {
    const double dev = std::abs(feature(f[k]) - feature(f[0]));
    if (dev > peak) peak = dev, apex = k;
  }
  if (peak <= 0) apex = f.size() / 2;
  size_t up = apex;
  for (size_t k = 0; k <= apex; ++k)
    if (std::abs(feature(f[k]) - feature(f[0])) >= intensityPercent / 100.0 * peak) {
      up = k;
      break;
    }
  // The recorded ramp's length in output frames, at most a third of the window.
  const int ramp = std::max(1, std::min(n / 3, static_cast<int>(std::lround((f[up].time - f[0].time) * fps)) + 1));
  std::vector<int64_t> out(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const int k = std::min(i, n - 1 - i);  // distance from the nearer end
    const double x01 = k >= ramp ? 1.0 : static_cast<double>(k) / ramp;
    out[i] = f[static_cast<size_t>(std::lround(x01 * up))].id;
  }
  return out;
}

}  // namespace

SpeechInput SpeechInput::fromText(std::string text) {
  SpeechInput s;
  s.text = std::move(text);
  return s;
}

SpeechInput SpeechInput::fromRecording(fs::path audio, std::string transcript) {
  SpeechInput s;
  s.audio = std::move(audio);
  s.transcript = std::move(transcript);
  return s;
}

bool SpeechInput::isValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (text.empty() == audio.empty()) return fail("give a text to say, or a recording (one of the two)");
  if (!audio.empty() && transcript.empty() && !labels)
    return fail("a recording needs its transcript or its phoneme labels");
  return true;
}

bool SynthesisOptions::isValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(fps >= 10 && fps <= 120)) return fail("the output frame rate must be within 10..120 fps");
  std::string w;
  if (!selection.isValid(&w)) return fail("selection: " + w);
  if (!transitions.isValid(&w)) return fail("transitions: " + w);
  if (!prosody.isValid(&w)) return fail("head motion: " + w);
  if (!blinks.isValid(&w)) return fail(w);
  if (!gaze.isValid(&w)) return fail(w);
  if (!tts.isValid(&w)) return fail("tts: " + w);
  if (!video.isValid(&w)) return fail("video: " + w);
  return true;
}

std::vector<Seconds> transferAccents(const LabelTimeline& tts, const LabelTimeline& rec) {
  std::vector<Seconds> out;
  const Tier *wa = tts.words(), *wb = rec.words();
  if (!wa || !wb) return out;
  auto speech = [](const Tier& t) {
    std::vector<const LabelInterval*> v;
    for (const auto& i : t.intervals)
      if (!isSilenceLabel(i.text)) v.push_back(&i);
    return v;
  };
  const auto a = speech(*wa), b = speech(*wb);
  if (a.size() != b.size() || a.empty()) return out;
  for (Seconds t : pitchAccents(tts)) {
    for (size_t k = 0; k < a.size(); ++k) {
      const TimeRange& r = a[k]->range;
      if (t < r.begin || t >= r.end) continue;
      const double x = (t - r.begin).count() / std::max(1e-6, r.duration().count());
      out.push_back(b[k]->range.begin + Seconds(x * b[k]->range.duration().count()));
      break;
    }
  }
  return out;
}

AnimationPlan planAnimation(const TalkingHead& head, const SpeechInput& in, const SynthesisOptions& o,
                            ProgressSink* progress) {
  NullProgress quiet;
  ProgressSink& p = progress ? *progress : quiet;
  std::string why;
  if (!in.isValid(&why)) throw DataError(why);
  if (!o.isValid(&why)) throw DataError(why);
  AnimationPlan plan;
  plan.fps = o.fps;
  auto t0 = Clock::now();
  // 1. Speech and its timeline.
  p.report(0, "speech");
  std::vector<std::pair<Seconds, ExpressionMarker>> expressions;
  if (!in.text.empty()) {
    TtsResult r = synthesize(in.text, o.tts);
    plan.audio = std::move(r.audio);
    plan.timeline = std::move(r.timeline);
    // Expressions (§3.4.6): a mouth expression goes into a silence of its length inserted at
    // its marker (latest first, so the earlier times stay); eye and brow expressions play over
    // whatever is said.
    for (const auto& m : r.markers)
      if (auto* e = std::get_if<ExpressionMarker>(&m.marker.what)) {
        if (!head.expression(e->part, e->name)) {
          std::string known;
          for (const auto& x : head.expressions())
            known += (known.empty() ? "" : ", ") + x.segment.part + "/" + x.segment.name;
          throw DataError("the model has no " + e->part + " expression \"" + e->name + "\" (" +
                          (known.empty() ? "it has none: record one" : "it has " + known) + ")");
        }
        expressions.push_back({m.time, *e});
      }
    for (size_t i = expressions.size(); i-- > 0;)
      if (expressions[i].second.part == "mouth") {
        insertSilence(plan.audio, plan.timeline, expressions[i].first, expressions[i].second.duration);
        for (size_t j = i + 1; j < expressions.size(); ++j) expressions[j].first += expressions[i].second.duration;
      }
    plan.accents = pitchAccents(plan.timeline);
  } else {
    if (!fs::exists(in.audio)) throw IoError("no such audio file", ErrorContext::inFile(in.audio));
    plan.audio = decodeAudio(in.audio);
    if (in.labels) {
      plan.timeline = *in.labels;
    } else {
      Aligner aligner;
      plan.timeline = aligner.align(plan.audio, in.transcript).timeline;
    }
    // Accents predicted from the words (the TTS's prosody model), placed on the recording.
    const std::string words = !in.transcript.empty() ? in.transcript : std::string();
    if (!words.empty()) plan.accents = transferAccents(synthesize(words, o.tts).timeline, plan.timeline);
  }
  if (!plan.timeline.phones()) throw DataError("the speech has no phone tier to synthesize the mouth from");
  plan.jawOpenings = jawOpenings(plan.timeline);
  plan.speechSeconds = since(t0);
  if (p.cancelRequested()) {
    plan.cancelled = true;
    return plan;
  }
  p.report(0.4, "unit selection");

  // 2. Unit selection at the recorded rate, the script at the output rate.
  auto t1 = Clock::now();
  const SelectionDatabase* db = &head.selection();
  SelectionDatabase reduced;
  if (!o.excludeSentence.empty()) {
    const int32_t seq = db->sequenceOf(o.excludeSentence);
    if (seq < 0) throw DataError("the model has no sentence \"" + o.excludeSentence + "\" to leave out");
    reduced = db->without(seq);
    db = &reduced;
  }
  const std::vector<Phoneme> target = targetPhonemes(plan.timeline, db->fps);
  // A recording (of the talent, presumably) brings its sound: the acoustic target. TTS speech is
  // another voice, whose cepstra say nothing of the talent's mouth.
  plan.acousticTarget = in.text.empty() && db->hasAcoustics() && o.selection.acousticNeighbours > 0 &&
                        o.selection.acousticTrajectoryWeight > 0;
  std::vector<float> heard;
  if (plan.acousticTarget) {
    std::vector<double> times(target.size());
    for (size_t t = 0; t < times.size(); ++t) times[t] = static_cast<double>(t) / db->fps;
    const FrameAcoustics sound = frameAcoustics(plan.audio, times);
    static_assert(FrameAcoustics::kCoefficients == SelectionDatabase::kAcousticCoefficients);
    heard = acousticOpeningTarget(*db, target, db->stackAcoustics(sound.frames), o.selection);
  }
  plan.selection = selectUnits(*db, target, o.selection, plan.acousticTarget ? &heard : nullptr);
  TransitionOptions tr = o.transitions;
  tr.outputFps = o.fps;
  plan.script = makeAnimationScript(*db, plan.selection, tr);
  plan.selectionSeconds = since(t1);
  if (p.cancelRequested()) {
    plan.cancelled = true;
    return plan;
  }
  p.report(0.8, "head motion, blinks, base frames");

  // 3. Frames of the output: as long as the sound.
  auto t2 = Clock::now();
  const int n = std::max(1, static_cast<int>(std::lround(plan.audio.duration().count() * o.fps)));
  if (plan.script.empty()) throw DataError("the selection produced no frames");
  plan.frames.resize(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const ScriptFrame& s = plan.script[std::min<size_t>(static_cast<size_t>(i), plan.script.size() - 1)];
    PlayerFrame& f = plan.frames[i];
    f.mouth = db->frameId[s.main];
    if (s.blend >= 0 && s.factor > 0) f.mouthBlend = db->frameId[s.blend], f.blend = s.factor;
  }
  // Head motion (the 3D renderer's; the 2.5D one plays recorded motion).
  MotionLibrary lib;
  const fs::path modelLib = head.database().dir() / "motions.json";
  if (!o.motionLibrary.empty())
    lib = MotionLibrary::read(o.motionLibrary), plan.motionLibrary = o.motionLibrary.string();
  else if (fs::exists(modelLib))
    lib = MotionLibrary::read(modelLib), plan.motionLibrary = modelLib.string();
  else
    lib = MotionLibrary::builtIn(), plan.motionLibrary = "built-in";
  plan.motion = planHeadMotion(n, o.fps, plan.accents, plan.jawOpenings, lib, o.seed, o.prosody);
  for (int i = 0; i < n; ++i) plan.frames[i].head = plan.motion.frames[i];
  // Blinks over the model's eye samples.
  if (head.overlay(parts::kEyeLeft) || head.overlay(parts::kEyeRight)) {
    plan.blinks = blinkSequence(n, o.fps, o.seed, o.blinks);
    const std::vector<int64_t> ids = head.eyeSamples().choose(plan.blinks, o.fps, o.seed);
    for (int i = 0; i < n; ++i) plan.frames[i].eyes = ids[i];
  }
  plan.gaze = gazeSequence(n, o.fps, o.seed, o.gaze);
  for (int i = 0; i < n; ++i) plan.frames[i].gazeDeg = plan.gaze[i];
  if (o.renderer == HeadRendererKind::TwoAndHalfD) {
    if (!head.hasBaseFace())
      throw DataError("the model has no base-face crops for the 2.5D renderer: use --renderer 3d");
    const std::vector<int64_t> base = chooseBaseFrames(head, n, o.fps, o.seed, o.excludeSentence);
    for (int i = 0; i < n; ++i) plan.frames[i].base = base[i];
  }
  // Expressions over their windows.
  for (const auto& [t, e] : expressions) {
    const int a = static_cast<int>(std::lround(t.count() * o.fps)),
              len = static_cast<int>(std::lround(e.duration.count() * o.fps));
    if (len < 3 || a >= n) continue;
    const std::vector<int64_t> ids = expressionFrames(*head.expression(e.part, e.name), len, o.fps, e.intensityPercent);
    for (int i = 0; i < len && a + i < n; ++i) {
      PlayerFrame& f = plan.frames[a + i];
      if (e.part == "mouth")
        f.mouth = ids[i], f.mouthBlend = -1, f.blend = 0;
      else
        f.eyes = ids[i];
    }
    plan.expressionWindows.push_back({a, std::min(n - 1, a + len - 1)});
  }
  // Closures of the target, in output frames.
  if (const Tier* ph = plan.timeline.phones())
    for (const auto& iv : ph->intervals) {
      auto p = phonemeFromName(iv.text);
      if (!p || !isBilabial(*p)) continue;
      const int a = static_cast<int>(std::ceil(iv.range.begin.count() * o.fps - 1e-9)),
                b = static_cast<int>(std::ceil(iv.range.end.count() * o.fps - 1e-9)) - 1;
      if (b >= a && a < n) plan.closures.push_back({a, std::min(b, n - 1)});
    }
  plan.planSeconds = since(t2);
  return plan;
}

std::string SynthesisReport::summary() const {
  char buf[800];
  std::snprintf(
      buf, sizeof buf,
      "%lld frames at %.0f fps (%.2f s of speech), %s\n"
      "unit selection: %d segments (%.1f frames on average), closures %d of %d kept closed, %d pitch accents%s\n"
      "time: speech %.3f s, selection %.3f s, planning %.3f s, rendering %.3f s (%.0f frames/s), encoding %.3f s; "
      "first frame after %.3f s; total %.2f s",
      static_cast<long long>(frames), fps, duration.count(), renderer.c_str(), segments, meanSegmentFrames,
      closureWindows - missedClosures, closureWindows, accents,
      acousticTarget ? ", the mouth following the recording's sound" : "", speechSeconds, selectionSeconds, planSeconds,
      renderSeconds, renderSeconds > 0 ? frames / renderSeconds : 0.0, encodeSeconds, firstFrameSeconds, totalSeconds);
  return buf;
}

SynthesisReport synthesizeVideo(const TalkingHead& head, const SpeechInput& input, const SynthesisOptions& options,
                                const fs::path& out, ProgressSink& progress, AnimationPlan* planOut) {
  const auto start = Clock::now();
  SynthesisReport rep;
  progress.report(0.0, "planning");
  AnimationPlan plan = planAnimation(head, input, options);
  // The 3D head textured from a recording drawn as the 2.5D base frames are (each seed its own).
  const int64_t texture = options.renderer == HeadRendererKind::ThreeD && head.hasBaseFace()
                              ? chooseTextureFrame(head, options.seed, options.excludeSentence)
                              : -1;
  std::unique_ptr<HeadRenderer> renderer = makeHeadRenderer(head, options.renderer, options.backend, texture);
  rep.renderer = renderer->description();
  rep.fps = options.fps;
  rep.duration = plan.audio.duration();
  rep.speechSeconds = plan.speechSeconds, rep.selectionSeconds = plan.selectionSeconds,
  rep.planSeconds = plan.planSeconds;
  rep.segments = plan.selection.segments();
  rep.meanSegmentFrames = plan.selection.averageSegmentLength();
  rep.acousticTarget = plan.acousticTarget;
  rep.closureWindows = plan.selection.closureWindows;
  rep.missedClosures = static_cast<int>(plan.selection.missedClosures.size());
  rep.accents = static_cast<int>(plan.accents.size());
  rep.motionEvents = plan.motion.events;

  const bool mp4 = out.extension() == ".mp4";
  const CameraIntrinsics& cam = head.camera();
  std::unique_ptr<VideoWriter> video;
  std::unique_ptr<PngSequenceWriter> png;
  VideoWriterOptions vo = options.video;
  vo.rate = FrameRate::fromPerSecond(options.fps);
  if (mp4) {
    if (out.has_parent_path()) fs::create_directories(out.parent_path());
    // H.264 4:2:0 needs even sizes: an odd camera size loses its last row or column.
    video = std::make_unique<VideoWriter>(out, cam.width / 2 * 2, cam.height / 2 * 2, vo, &plan.audio);
  } else {
    fs::create_directories(out);
    png = std::make_unique<PngSequenceWriter>(out);
    writeWav(out / "speech.wav", plan.audio);
  }
  double render = 0, encode = 0;
  for (size_t i = 0; i < plan.frames.size(); ++i) {
    if (progress.cancelRequested()) {
      rep.cancelled = true;
      break;
    }
    auto t = Clock::now();
    cv::Mat img = renderer->render(plan.frames[i]);
    render += since(t);
    if (i == 0) rep.firstFrameSeconds = since(start);
    t = Clock::now();
    if (video)
      video->write(img(cv::Rect(0, 0, cam.width / 2 * 2, cam.height / 2 * 2)));
    else
      png->write(img);
    encode += since(t);
    ++rep.frames;
    if (i % 10 == 0) progress.report(static_cast<double>(i + 1) / plan.frames.size(), "rendering");
  }
  if (!rep.cancelled) {
    auto t = Clock::now();
    if (video) video->finish();
    encode += since(t);
    progress.report(1.0, "done");
  }
  if (planOut) *planOut = std::move(plan);
  rep.renderSeconds = render, rep.encodeSeconds = encode;
  rep.totalSeconds = since(start);
  return rep;
}

}  // namespace thead::core

namespace thead::core {

void writeAnimationScript(const AnimationPlan& plan, const TalkingHead& head, const std::filesystem::path& file) {
  nlohmann::ordered_json j;
  j["format"] = "thead-animation-script";
  j["version"] = 2;
  j["fps"] = plan.fps;
  j["motion_library"] = plan.motionLibrary;
  nlohmann::ordered_json ev = nlohmann::ordered_json::array();
  for (const auto& e : plan.motion.events)
    ev.push_back({{"time", e.time.count()}, {"motion", e.what}, {"source", e.source}});
  j["head_events"] = ev;
  nlohmann::ordered_json frames = nlohmann::ordered_json::array();
  auto where = [&](int64_t id) {
    const ModelFrame& f = head.frame(id);
    return f.sentence + ":" + std::to_string(f.frame);
  };
  for (size_t i = 0; i < plan.frames.size(); ++i) {
    const PlayerFrame& f = plan.frames[i];
    nlohmann::ordered_json r{{"frame", i}, {"mouth", where(f.mouth)}};
    if (f.mouthBlend >= 0) r["blend"] = where(f.mouthBlend), r["blend_weight"] = f.blend;
    if (f.eyes >= 0) r["eyes"] = where(f.eyes);
    if (i < plan.blinks.size()) r["lids"] = plan.blinks[i].openness;
    if (f.base >= 0) r["base"] = where(f.base);
    r["head_deg"] = {f.head.rotationDeg.x, f.head.rotationDeg.y, f.head.rotationDeg.z};
    r["shoulders_mm"] = {f.head.shiftMm.x, f.head.shiftMm.y, f.head.shiftMm.z};
    frames.push_back(r);
  }
  j["frames"] = frames;
  writeTextFile(file, j.dump(1) + "\n");
}

}  // namespace thead::core
