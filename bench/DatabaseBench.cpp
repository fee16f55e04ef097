// The model's sample store (thesis §3.5.2): decoding any one sample (goal: <= 2 ms), a run of
// consecutive samples (goal: >= 500 per second), normalizing one part of a frame, and a
// scrubbing edit with its recomputation. The model is THEAD_BENCH_MODEL when set (e.g. a GRID
// s1 model from `thead build-db`), else one built once from a 6-sentence virtual-talent session
// (its ground truth standing in for the analysis) in the temporary folder.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <random>

#include <benchmark/benchmark.h>

#include "thead/database/BuildModel.h"
#include "thead/database/ModelDatabase.h"
#include "thead/model/GenericHead.h"
#include "thead/pipeline/TalentModel.h"
#include "thead/samples/PartNormalizer.h"
#include "thead/talent/RecordTalent.h"
#include "thead/talent/TalentTraining.h"

using namespace thead::core;
namespace fs = std::filesystem;

namespace {

fs::path benchModel() {
  static const fs::path p = [] {
    if (const char* env = std::getenv("THEAD_BENCH_MODEL")) return fs::path(env);
    fs::path root = fs::temp_directory_path() / "thead-bench-db";
    fs::path model = root / "model";
    if (fs::exists(model / "model.json")) return model;
    const HeadModel head = buildGenericHead();
    NullProgress np;
    createTalentModel({root / "session", model, head},
                      TalentModelOptions::virtualTalentTruth(talentSentences(6, 3), {}), np);
    return model;
  }();
  return p;
}

}  // namespace

static void BM_RandomSample(benchmark::State& state, const char* part) {
  ModelDatabase db = ModelDatabase::open(benchModel());
  std::vector<int64_t> ids;
  for (const auto& f : db.frames()) ids.push_back(f.id);
  std::mt19937 rng(5);
  std::uniform_int_distribution<size_t> pick(0, ids.size() - 1);
  std::vector<double> ms;
  for (auto _ : state) {
    auto t0 = std::chrono::steady_clock::now();
    auto img = db.sample(part, ids[pick(rng)]);
    benchmark::DoNotOptimize(img);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  state.counters["median_ms"] = ms[ms.size() / 2];
  state.counters["p95_ms"] = ms[ms.size() * 95 / 100];
  state.counters["max_ms"] = ms.back();
  const ModelPart& p = db.part(part);
  state.SetLabel(std::to_string(p.view.width) + "x" + std::to_string(p.view.height) + ", " + std::to_string(p.samples) +
                 " samples");
}
BENCHMARK_CAPTURE(BM_RandomSample, mouth, "mouth")->Unit(benchmark::kMillisecond)->Iterations(1000);
BENCHMARK_CAPTURE(BM_RandomSample, eye, "eye-left")->Unit(benchmark::kMillisecond)->Iterations(1000);
BENCHMARK_CAPTURE(BM_RandomSample, base, "base")->Unit(benchmark::kMillisecond)->Iterations(300);

static void BM_SequentialSamples(benchmark::State& state) {
  ModelDatabase db = ModelDatabase::open(benchModel());
  std::vector<int64_t> ids;
  for (const auto& f : db.frames()) ids.push_back(f.id);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(db.sample("mouth", ids[i]));
    i = (i + 1) % ids.size();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SequentialSamples)->Unit(benchmark::kMicrosecond);

static void BM_NormalizeMouth(benchmark::State& state) {
  HeadModel head = buildGenericHead();
  CameraIntrinsics cam = CameraIntrinsics::talentDefault(640, 480);
  PartNormalizer n(head, "mouth", 1.7);
  cv::Mat frame(480, 640, CV_8UC3, cv::Scalar(90, 120, 160));
  cv::randu(frame, cv::Scalar::all(0), cv::Scalar::all(255));
  Pose pose;
  pose.rotationDeg = {4, -6, 2};
  pose.translationMm = {0, 30, 800};
  for (auto _ : state) benchmark::DoNotOptimize(n.normalize(frame, pose, cam).data);
  state.SetLabel(std::to_string(n.view().width) + "x" + std::to_string(n.view().height));
}
BENCHMARK(BM_NormalizeMouth)->Unit(benchmark::kMicrosecond);

static void BM_DiscardAndUndo(benchmark::State& state) {
  fs::path copy = fs::temp_directory_path() / "thead-bench-db-edit";
  fs::remove_all(copy);
  fs::copy(benchModel(), copy, fs::copy_options::recursive);
  ModelDatabase db = ModelDatabase::open(copy);
  const std::string s = db.frames().front().sentence;
  for (auto _ : state) {
    db.discard(s, FrameRange{0, 10}, "bench");
    db.undo();
  }
  state.SetLabel(std::to_string(db.statistics().frames) + " frames; each iteration = 2 transactions");
}
BENCHMARK(BM_DiscardAndUndo)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
