// Label file speed: formatting and parsing a long TextGrid (a 5-minute session's phones).
#include <benchmark/benchmark.h>

#include "thead/labels/LabelFormat.h"

using namespace thead::core;

namespace {
LabelTimeline longTimeline(int phones) {
  LabelTimeline tl;
  Tier ph = Tier::intervalTier("phones");
  Tier w = Tier::intervalTier("words");
  const char* labels[] = {"b", "ao", "y", "sh", "iy", "m", "aa"};
  for (int i = 0; i < phones; ++i) {
    ph.intervals.push_back({{Seconds(i * 0.08), Seconds((i + 1) * 0.08)}, labels[i % 7]});
    if (i % 4 == 3) w.intervals.push_back({{Seconds((i - 3) * 0.08), Seconds((i + 1) * 0.08)}, "word"});
  }
  tl.tiers = {ph, w};
  tl.extent = {Seconds(0), Seconds(phones * 0.08)};
  return tl;
}
}  // namespace

static void BM_TextGridFormat(benchmark::State& state) {
  LabelTimeline tl = longTimeline(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(formatLabels(tl, LabelFormat::TextGridLong));
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_TextGridFormat)->Arg(4000)->Unit(benchmark::kMillisecond);

static void BM_TextGridParse(benchmark::State& state) {
  std::string text = formatLabels(longTimeline(static_cast<int>(state.range(0))), LabelFormat::TextGridLong);
  for (auto _ : state) benchmark::DoNotOptimize(parseLabels(text, "bench.TextGrid"));
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(text.size()));
}
BENCHMARK(BM_TextGridParse)->Arg(4000)->Unit(benchmark::kMillisecond);

static void BM_ThesisParse(benchmark::State& state) {
  std::string text = formatLabels(longTimeline(static_cast<int>(state.range(0))), LabelFormat::Thesis);
  for (auto _ : state) benchmark::DoNotOptimize(parseLabels(text, "bench.phn"));
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(text.size()));
}
BENCHMARK(BM_ThesisParse)->Arg(4000)->Unit(benchmark::kMillisecond);
