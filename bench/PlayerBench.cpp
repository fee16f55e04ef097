// The player (thesis §3.5.2): latency from a request to the first frame of a 4-second sentence
// with the model open (the thesis asks <= 0.5 s for a dialog), rendering frames of each
// renderer at the model's size, and a whole synthesis to MP4. The model is THEAD_BENCH_MODEL
// when set (read with its MODEL/head), else a 640x480 virtual-talent model of 12 sentences
// built once under the temp folder.
#include <cstdlib>
#include <filesystem>

#include <benchmark/benchmark.h>

#include "thead/database/BuildModel.h"
#include "thead/mesh/HeadModelIo.h"
#include "thead/model/GenericHead.h"
#include "thead/model/MaskContours.h"
#include "thead/pipeline/TalentModel.h"
#include "thead/player/Preview.h"
#include "thead/player/Synthesize.h"
#include "thead/talent/RecordTalent.h"
#include "thead/talent/TalentTraining.h"

using namespace thead::core;
namespace fs = std::filesystem;

namespace {

// About four seconds of speech.
const char* kSentence = "Please place the blue box by the window, and bring me my map of the bay.";

/// The model's folder (built the first time) and the head model to open it with.
std::pair<fs::path, HeadModel> modelToOpen() {
  if (const char* env = std::getenv("THEAD_BENCH_MODEL"))
    return {env, thead::mesh::readHeadModel(fs::path(env) / "head")};
  fs::path root = fs::temp_directory_path() / "thead-bench-player";
  fs::path model = root / "model";
  HeadModel generic = buildGenericHead();
  if (!fs::exists(model / "model.json")) {
    NullProgress np;
    createTalentModel({root / "session", model, generic},
                      TalentModelOptions::virtualTalentTruth(talentSentences(12, 5), {}), np);
  }
  return {model, generic};
}

TalkingHead& head() {
  static TalkingHead th = [] {
    auto [dir, h] = modelToOpen();
    return TalkingHead::open(dir, std::move(h));
  }();
  return th;
}

/// Opening the model (thead-preview's File > Open; its progress bar shows past 0.3 s).
void BM_OpenModel(benchmark::State& state) {
  const auto [dir, h] = modelToOpen();
  for (auto _ : state) benchmark::DoNotOptimize(TalkingHead::open(dir, h));
  state.SetLabel(std::to_string(head().frames().size()) + " frames");
}

SynthesisOptions options(HeadRendererKind kind, RendererKind backend) {
  SynthesisOptions o;
  o.renderer = kind;
  o.backend = backend;
  return o;
}

void BM_FirstFrame(benchmark::State& state, HeadRendererKind kind, RendererKind backend) {
  TalkingHead& th = head();
  const SpeechInput in = SpeechInput::fromText(kSentence);
  double seconds = 0;
  for (auto _ : state) {
    AnimationPlan plan = planAnimation(th, in, options(kind, backend));
    auto r = makeHeadRenderer(th, kind, backend);
    benchmark::DoNotOptimize(r->render(plan.frames.front()));
    seconds = plan.audio.duration().count();
  }
  state.counters["speech_s"] = seconds;
}

/// thead-preview's Ctrl+Enter: the plan with every frame explained (planPreview), then frame 0.
void BM_PreviewFirstFrame(benchmark::State& state) {
  TalkingHead& th = head();
  const SpeechInput in = SpeechInput::fromText(kSentence);
  for (auto _ : state) {
    PreviewResult r = planPreview(th, in, options(HeadRendererKind::TwoAndHalfD, RendererKind::Cpu));
    auto renderer = makeHeadRenderer(th, HeadRendererKind::TwoAndHalfD, RendererKind::Cpu);
    benchmark::DoNotOptimize(renderer->render(r.plan.frames.front()));
  }
}

void BM_RenderFrames(benchmark::State& state, HeadRendererKind kind, RendererKind backend) {
  TalkingHead& th = head();
  AnimationPlan plan = planAnimation(th, SpeechInput::fromText(kSentence), options(kind, backend));
  auto r = makeHeadRenderer(th, kind, backend);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(r->render(plan.frames[i]));
    i = (i + 1) % plan.frames.size();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(r->description() + ", " + std::to_string(th.camera().width) + "x" +
                 std::to_string(th.camera().height));
}

void BM_SynthesizeToMp4(benchmark::State& state) {
  TalkingHead& th = head();
  const fs::path out = fs::temp_directory_path() / "thead-bench-player.mp4";
  double speech = 0;
  for (auto _ : state) {
    NullProgress np;
    SynthesisReport r = synthesizeVideo(th, SpeechInput::fromText(kSentence), SynthesisOptions{}, out, np);
    speech = r.duration.count();
  }
  state.counters["speech_s"] = speech;
  fs::remove(out);
}

}  // namespace

BENCHMARK_CAPTURE(BM_FirstFrame, 2_5d, HeadRendererKind::TwoAndHalfD, RendererKind::Cpu)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FirstFrame, 3d_cpu, HeadRendererKind::ThreeD, RendererKind::Cpu)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FirstFrame, 3d_auto, HeadRendererKind::ThreeD, RendererKind::Auto)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderFrames, 2_5d, HeadRendererKind::TwoAndHalfD, RendererKind::Cpu)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderFrames, 3d_cpu, HeadRendererKind::ThreeD, RendererKind::Cpu)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderFrames, 3d_auto, HeadRendererKind::ThreeD, RendererKind::Auto)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PreviewFirstFrame)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OpenModel)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SynthesizeToMp4)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_MAIN();
