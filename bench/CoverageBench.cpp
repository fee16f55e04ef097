// Corpus coverage speed: loading CMUdict, and measuring the largest word list
// (wamerican-huge, ~350K words) at all five viseme levels. Skips what is not installed.
#include <filesystem>

#include <benchmark/benchmark.h>

#include "thead/corpus/Coverage.h"
#include "thead/speech/LetterToSound.h"

using namespace thead::core;

namespace {
const char* kHuge = "/usr/share/dict/american-english-huge";
const char* kSmall = "/usr/share/dict/american-english";
const Lexicon& lexicon() {
  static const Lexicon lex = Lexicon::loadCmudict(Lexicon::defaultCmudictPath());
  return lex;
}
}  // namespace

static void BM_LoadCmudict(benchmark::State& state) {
  if (!std::filesystem::exists(Lexicon::defaultCmudictPath())) return state.SkipWithError("CMUdict not installed");
  for (auto _ : state) benchmark::DoNotOptimize(Lexicon::loadCmudict(Lexicon::defaultCmudictPath()).wordCount());
}
BENCHMARK(BM_LoadCmudict)->Unit(benchmark::kMillisecond);

static void BM_CoverageWordList(benchmark::State& state, const char* path, bool lts) {
  if (!std::filesystem::exists(path) || !std::filesystem::exists(Lexicon::defaultCmudictPath()))
    return state.SkipWithError("word list or CMUdict not installed");
  NullProgress np;
  uint64_t words = 0;
  for (auto _ : state) {
    CoverageOptions o;
    if (lts) o.fallback = [](const std::string& w) { return lettersToSound(w); };
    CoverageReport r =
        computeCoverage({{"w", CorpusKind::WordList, path}}, lexicon(), VisemeHierarchy::builtin(), o, np);
    words = r.corpora[0].wordTokens;
    benchmark::DoNotOptimize(r);
  }
  state.counters["words"] = static_cast<double>(words);
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(words));
}
BENCHMARK_CAPTURE(BM_CoverageWordList, wamerican, kSmall, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CoverageWordList, wamerican_huge, kHuge, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CoverageWordList, wamerican_huge_with_lts, kHuge, true)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
