// Random access speed: frame N of a 25 fps MPEG-1 file (a GRID clip when ../shared/data is
// there, else a generated testsrc clip of the same size and GOP), in random order; the goal is
// a median of at most 2 ms on the 2-core development machine. Also: opening with a saved index,
// building the index, and sequential reading.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "thead/media/VideoReader.h"

using namespace thead::core;
namespace fs = std::filesystem;

namespace {

fs::path clip() {
  static const fs::path p = [] {
    fs::path grid = fs::path(THEAD_SHARED_DATA_DIR) / "grid/s1/bbaf2n.mpg";
    if (fs::exists(grid)) return grid;
    fs::path gen = fs::temp_directory_path() / "thead-bench-mpeg1.mpg";
    if (!fs::exists(gen)) {
      std::string cmd =
          "ffmpeg -v error -y -f lavfi -t 3 -i testsrc=size=360x288:rate=25 -c:v mpeg1video -g 12 -q:v 4 '" +
          gen.string() + "'";
      if (std::system(cmd.c_str()) != 0) return fs::path();
    }
    return gen;
  }();
  return p;
}

VideoReaderOptions options() {
  VideoReaderOptions o;
  o.indexDir = fs::temp_directory_path() / "thead-bench-index";
  return o;
}

}  // namespace

static void BM_RandomAccessMpeg1(benchmark::State& state) {
  if (clip().empty()) return state.SkipWithError("no MPEG-1 clip (ffmpeg missing?)");
  auto reader = VideoReader::open(clip(), options());
  std::mt19937 rng(1);
  std::uniform_int_distribution<int64_t> pick(0, reader->frameCount() - 1);
  for (auto _ : state) benchmark::DoNotOptimize(reader->frame(pick(rng)).data);
  state.SetLabel(clip().filename().string());
}
BENCHMARK(BM_RandomAccessMpeg1)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

// The goal is on the median of single accesses: time each one and report median and 95th
// percentile as counters (milliseconds).
static void BM_RandomAccessMpeg1PerAccess(benchmark::State& state) {
  if (clip().empty()) return state.SkipWithError("no MPEG-1 clip");
  auto reader = VideoReader::open(clip(), options());
  std::mt19937 rng(2);
  std::uniform_int_distribution<int64_t> pick(0, reader->frameCount() - 1);
  std::vector<double> ms;
  for (auto _ : state) {
    auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(reader->frame(pick(rng)).data);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  state.counters["median_ms"] = ms[ms.size() / 2];
  state.counters["p95_ms"] = ms[ms.size() * 95 / 100];
  state.counters["max_ms"] = ms.back();
}
BENCHMARK(BM_RandomAccessMpeg1PerAccess)->Unit(benchmark::kMillisecond)->Iterations(2000);

static void BM_SequentialMpeg1(benchmark::State& state) {
  if (clip().empty()) return state.SkipWithError("no MPEG-1 clip");
  auto reader = VideoReader::open(clip(), options());
  int64_t n = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(reader->frame(n).data);
    n = (n + 1) % reader->frameCount();
  }
}
BENCHMARK(BM_SequentialMpeg1)->Unit(benchmark::kMillisecond);

static void BM_OpenWithSavedIndex(benchmark::State& state) {
  if (clip().empty()) return state.SkipWithError("no MPEG-1 clip");
  VideoReader::open(clip(), options());
  for (auto _ : state) benchmark::DoNotOptimize(VideoReader::open(clip(), options())->frameCount());
}
BENCHMARK(BM_OpenWithSavedIndex)->Unit(benchmark::kMillisecond);

static void BM_BuildIndex(benchmark::State& state) {
  if (clip().empty()) return state.SkipWithError("no MPEG-1 clip");
  VideoReaderOptions o = options();
  o.cacheIndex = false;
  for (auto _ : state) benchmark::DoNotOptimize(VideoReader::open(clip(), o)->frameCount());
}
BENCHMARK(BM_BuildIndex)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
