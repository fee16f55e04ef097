// Virtual-talent render speed (one 640x480 frame: deform, pose, render, camera noise) on each
// renderer, and the ground truth of a frame. Goal: ~30 sentences (~2800 frames) recorded in
// under a minute on 2 cores, encoding included.
#include <benchmark/benchmark.h>

#include "thead/model/GenericHead.h"
#include "thead/talent/VirtualTalent.h"

using namespace thead::core;

static void BM_TalentFrame(benchmark::State& state) {
  const RendererKind kind = state.range(0) ? RendererKind::OpenGl : RendererKind::Cpu;
  if (kind == RendererKind::OpenGl && !openGlAvailable()) {
    state.SkipWithError("no offscreen OpenGL context");
    return;
  }
  VirtualTalent talent(buildGenericHead(), GenericHeadShape{}, TalentAppearance{},
                       CameraIntrinsics::talentDefault(640, 480));
  auto r = makeRenderer(kind, talent.camera());
  FaceState s;
  s.head.rotationDeg = {3, -5, 1};
  s.mouth = {52, 3, 7, 0, 6};
  uint64_t k = 0;
  for (auto _ : state) {
    cv::Mat img = talent.render(*r, s, ++k);
    benchmark::DoNotOptimize(img.data);
  }
  state.SetLabel(r->description());
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TalentFrame)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

static void BM_TalentTruth(benchmark::State& state) {
  VirtualTalent talent(buildGenericHead(), GenericHeadShape{}, TalentAppearance{},
                       CameraIntrinsics::talentDefault(640, 480));
  FaceState s;
  s.mouth = {52, 3, 7, 0, 6};
  for (auto _ : state) benchmark::DoNotOptimize(talent.truth(s).points.data());
}
BENCHMARK(BM_TalentTruth)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
