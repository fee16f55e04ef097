// Unit selection speed (thesis §3.5.2; goal: a 4-second sentence planned in <= 4 ms over 80K
// samples): a synthetic database of N samples (75-frame sequences of phoneme segments 2-8 frames
// long, 30 features, a random viseme distance matrix) and a 120-frame target (4 s at 30 fps);
// BM_UnitSelection/N for database sizes, BM_UnitSelectionBeam/W for beam widths at 80K, with the
// default options (context 13 + 13 frames, beam 5..40, 10 continuations). THEAD_BENCH_KERNELS=plain
// or avx512 runs those kernels (SelectionOptions::kernels) instead of the widest.
#include <cstdlib>
#include <map>
#include <random>

#include <benchmark/benchmark.h>

#include "thead/database/ModelDatabase.h"
#include "thead/synthesis/UnitSelection.h"

using namespace thead::core;

namespace {

std::vector<Phoneme> randomPhonemes(std::mt19937& rng, int frames) {
  std::uniform_int_distribution<int> ph(0, kPhonemeCount - 1), len(2, 8);
  std::vector<Phoneme> out;
  while (static_cast<int>(out.size()) < frames) {
    Phoneme p = static_cast<Phoneme>(ph(rng));
    for (int k = len(rng); k > 0 && static_cast<int>(out.size()) < frames; --k) out.push_back(p);
  }
  return out;
}

const SelectionDatabase& database(int n) {
  static std::map<int, SelectionDatabase> cache;
  auto it = cache.find(n);
  if (it != cache.end()) return it->second;
  std::mt19937 rng(7);
  SelectionDatabase db;
  db.featureCount = 30;
  std::normal_distribution<float> g(0, 1);
  for (int s = 0; static_cast<int>(db.size()) < n; ++s) {
    auto ph = randomPhonemes(rng, 75);
    for (int f = 0; f < 75 && static_cast<int>(db.size()) < n; ++f) {
      db.frameId.push_back(static_cast<int64_t>(db.size()));
      db.sequence.push_back(s);
      db.frame.push_back(f);
      db.phoneme.push_back(static_cast<uint8_t>(index(ph[f])));
      for (int k = 0; k < 30; ++k) db.features.push_back(g(rng));
    }
  }
  std::uniform_real_distribution<float> u(0.1f, 1.f);
  for (int a = 0; a < kPhonemeCount; ++a)
    for (int b = 0; b <= a; ++b) db.distances.d[a][b] = db.distances.d[b][a] = a == b ? 0.f : u(rng);
  db.buildLookup(3);
  return cache.emplace(n, std::move(db)).first->second;
}

/// The default options, with the kernels THEAD_BENCH_KERNELS names (best, avx512, plain).
SelectionOptions benchOptions() {
  SelectionOptions o;
  if (const char* k = std::getenv("THEAD_BENCH_KERNELS"))
    if (auto kernels = selectionKernelsFromName(k)) o.kernels = *kernels;
  return o;
}

}  // namespace

static void BM_UnitSelection(benchmark::State& state) {
  const SelectionDatabase& db = database(static_cast<int>(state.range(0)));
  std::mt19937 rng(11);
  const std::vector<Phoneme> target = randomPhonemes(rng, 120);
  SelectionOptions o = benchOptions();
  int64_t nodes = 0;
  for (auto _ : state) nodes = selectUnits(db, target, o).graphNodes;
  state.counters["graph_nodes"] = static_cast<double>(nodes);
  state.SetLabel(unitSelectionKernel(o.kernels));
}
BENCHMARK(BM_UnitSelection)->Arg(10000)->Arg(20000)->Arg(40000)->Arg(80000)->Unit(benchmark::kMillisecond);

static void BM_UnitSelectionBeam(benchmark::State& state) {
  const SelectionDatabase& db = database(80000);
  std::mt19937 rng(11);
  const std::vector<Phoneme> target = randomPhonemes(rng, 120);
  SelectionOptions o = benchOptions();
  o.maxLen = static_cast<int>(state.range(0));
  o.minLen = std::min(o.minLen, o.maxLen);
  for (auto _ : state) benchmark::DoNotOptimize(selectUnits(db, target, o).totalCost);
}
BENCHMARK(BM_UnitSelectionBeam)->Arg(20)->Arg(65)->Arg(150)->Unit(benchmark::kMillisecond);

// The acoustic target (beyond the thesis) of a 120-frame target over N samples with random
// sound: the nearest entries of the same phoneme for every frame (default options: 20, the
// silences also by their place in the silence).
static void BM_AcousticTarget(benchmark::State& state) {
  SelectionDatabase db = database(static_cast<int>(state.range(0)));
  std::mt19937 rng(13);
  std::normal_distribution<float> g(0, 1);
  db.opening.resize(db.size());
  for (float& x : db.opening) x = std::abs(g(rng)) * 3;
  db.acoustics.resize(db.size() * SelectionDatabase::kAcousticDims);
  for (float& x : db.acoustics) x = g(rng);
  db.acousticScale.fill(1.f);
  const std::vector<Phoneme> target = randomPhonemes(rng, 120);
  std::vector<SelectionDatabase::AcousticFrame> sound(target.size());
  for (auto& f : sound)
    for (float& x : f) x = g(rng);
  const std::vector<float> heard = db.stackAcoustics(sound);
  SelectionOptions o = benchOptions();
  for (auto _ : state) benchmark::DoNotOptimize(acousticOpeningTarget(db, target, heard, o).data());
}
BENCHMARK(BM_AcousticTarget)->Arg(20000)->Arg(80000)->Unit(benchmark::kMillisecond);

// A real model (THEAD_BENCH_MODEL, e.g. the GRID s1 model: its viseme matrix, features and
// phonetic contexts) grown to N samples by repeating its sentences; the target is a 4-s stretch
// of its own sentences' phonemes. Skipped without the variable.
static void BM_UnitSelectionModel(benchmark::State& state) {
  const char* dir = std::getenv("THEAD_BENCH_MODEL");
  if (!dir) {
    state.SkipWithError("set THEAD_BENCH_MODEL to a model folder (thead build-db)");
    return;
  }
  static std::map<int, SelectionDatabase> cache;
  const int n = static_cast<int>(state.range(0));
  if (!cache.count(n)) {
    const SelectionDatabase one = SelectionDatabase::fromModel(ModelDatabase::open(dir));
    SelectionDatabase db = one;
    db.lists.clear();
    const int seqs = static_cast<int>(one.sequenceNames.size());
    for (int copy = 1; static_cast<int>(db.size()) < n; ++copy)
      for (size_t e = 0; e < one.size() && static_cast<int>(db.size()) < n; ++e) {
        db.frameId.push_back(one.frameId[e]);
        db.sequence.push_back(one.sequence[e] + copy * seqs);
        db.frame.push_back(one.frame[e]);
        db.phoneme.push_back(one.phoneme[e]);
        db.opening.push_back(one.opening[e]);
        db.features.insert(db.features.end(), one.features.begin() + static_cast<std::ptrdiff_t>(e * one.featureCount),
                           one.features.begin() + static_cast<std::ptrdiff_t>((e + 1) * one.featureCount));
      }
    db.sequenceNames.resize(static_cast<size_t>(db.sequence.back() + 1), "copy");
    db.buildLookup(one.visemeLevel);
    cache.emplace(n, std::move(db));
  }
  const SelectionDatabase& db = cache.at(n);
  std::vector<Phoneme> target;
  for (size_t e = 0; e < db.size() && target.size() < static_cast<size_t>(4 * db.fps); ++e)
    target.push_back(static_cast<Phoneme>(db.phoneme[e]));
  SelectionOptions o = benchOptions();
  int64_t nodes = 0;
  for (auto _ : state) nodes = selectUnits(db, target, o).graphNodes;
  state.counters["graph_nodes"] = static_cast<double>(nodes);
  state.counters["frames"] = static_cast<double>(target.size());
  state.SetLabel(unitSelectionKernel(o.kernels));
}
BENCHMARK(BM_UnitSelectionModel)->Arg(28000)->Arg(80000)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
