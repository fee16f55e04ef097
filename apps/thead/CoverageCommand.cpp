// thead coverage: tri-viseme coverage of text corpora (thesis §2.4.5, Fig. 2.9, 2.10).
#include <chrono>
#include <cstdio>

#include "Commands.h"
#include "ConsoleProgress.h"
#include "thead/base/Error.h"
#include "thead/corpus/Coverage.h"
#include "thead/speech/LetterToSound.h"

namespace thead::app {
namespace {

struct CoverageArgs {
  std::vector<int> levels;
  std::vector<std::string> words, sentences;
  std::string plot, plotLevels, lexicon, visemes;
  int plotLevel = 2;
  bool firstPronunciation = false;
  bool noLetterToSound = false;
};

int runCoverage(const CoverageArgs& a) {
  if (a.words.empty() && a.sentences.empty())
    throw core::DataError("give at least one corpus with --words FILE or --sentences FILE");
  auto t0 = std::chrono::steady_clock::now();
  core::VisemeHierarchy visemes =
      a.visemes.empty() ? core::VisemeHierarchy::builtin() : core::VisemeHierarchy::load(a.visemes);
  core::Lexicon lexicon = core::Lexicon::loadCmudict(a.lexicon.empty() ? core::Lexicon::defaultCmudictPath()
                                                                       : std::filesystem::path(a.lexicon));
  auto t1 = std::chrono::steady_clock::now();

  core::CoverageOptions opt;
  opt.levels = a.levels;
  opt.allPronunciations = !a.firstPronunciation;
  if (!a.noLetterToSound) opt.fallback = [](const std::string& w) { return core::lettersToSound(w); };
  if (!a.plot.empty() && !opt.levels.empty() &&
      std::find(opt.levels.begin(), opt.levels.end(), a.plotLevel) == opt.levels.end())
    opt.levels.push_back(a.plotLevel);
  std::string why;
  if (!opt.isValid(visemes, &why)) throw core::DataError(why);
  if (a.plotLevel < 0 || a.plotLevel >= visemes.levelCount())
    throw core::DataError("--plot-level " + std::to_string(a.plotLevel) + " does not exist");

  std::vector<core::CorpusSpec> corpora;
  for (const auto& w : a.words) corpora.push_back(core::CorpusSpec::fromArgument(w, core::CorpusKind::WordList));
  for (const auto& s : a.sentences) corpora.push_back(core::CorpusSpec::fromArgument(s, core::CorpusKind::Sentences));
  core::CoverageReport report;
  {
    ConsoleProgress progress;
    report = core::computeCoverage(corpora, lexicon, visemes, opt, progress);
  }
  auto t2 = std::chrono::steady_clock::now();

  std::printf("%s", report.table().c_str());
  int failed = 0;
  for (const auto& c : report.corpora) {
    if (!c.error.empty()) {
      ++failed;
      continue;
    }
    if (c.unknownTokens > 0) {
      std::printf("%s: %llu word(s) could not be pronounced, skipped, e.g.:", c.corpus.name.c_str(),
                  static_cast<unsigned long long>(c.unknownTokens));
      for (const auto& w : c.unknownSample) std::printf(" %s", w.c_str());
      std::printf("\n");
    }
  }
  if (!a.plot.empty()) {
    size_t k = std::find(report.levels.begin(), report.levels.end(), a.plotLevel) - report.levels.begin();
    core::writeCoveragePlot(report, k, a.plot);
    std::printf("plot (level %d) written to %s\n", a.plotLevel, a.plot.c_str());
  }
  if (!a.plotLevels.empty()) {
    core::writeCoverageByLevelPlot(report, a.plotLevels);
    std::printf("coverage by level written to %s\n", a.plotLevels.c_str());
  }
  using ms = std::chrono::duration<double, std::milli>;
  std::printf("time: lexicon %.0f ms, corpora %.0f ms\n", ms(t1 - t0).count(), ms(t2 - t1).count());
  if (failed) std::fprintf(stderr, "thead: %d corpus file(s) could not be read (see the table)\n", failed);
  return failed ? 1 : 0;
}

}  // namespace

void addCoverageCommand(CLI::App& app, CommandRun& run) {
  auto args = std::make_shared<CoverageArgs>();
  CLI::App* c = app.add_subcommand("coverage", "Tri-viseme coverage of word lists and sentence files (Fig. 2.9, 2.10)");
  c->add_option("--level", args->levels, "viseme level(s) to measure, 0-4 (default: all)")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);  // one value a use: repeat the option
  c->add_option("--words", args->words, "word list, one word a line; NAME=FILE names it in the table")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);  // one value a use: repeat the option
  c->add_option("--sentences", args->sentences, "sentence file, one sentence a line; NAME=FILE names it")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);  // one value a use: repeat the option
  c->add_option("--plot", args->plot, "write the plot of Fig. 2.10 to this PNG");
  c->add_option("--plot-levels", args->plotLevels,
                "write the graph of Fig. 2.9 (coverage against viseme count) to this PNG");
  c->add_option("--plot-level", args->plotLevel, "viseme level of the plot (default 2, the 18 visemes of Fig. 2.10)");
  c->add_option("--lexicon", args->lexicon, "CMUdict file (default: pocketsphinx-en-us's cmudict-en-us.dict)");
  c->add_option("--visemes", args->visemes, "viseme tables in the visemes.txt format (default: built in)");
  c->add_flag("--no-letter-to-sound", args->noLetterToSound,
              "skip words CMUdict lacks instead of pronouncing them by Flite's letter-to-sound rules");
  c->add_flag("--first-pronunciation", args->firstPronunciation,
              "word lists: count only each word's first pronunciation");
  c->callback([args, &run] { run = [args] { return runCoverage(*args); }; });
}

}  // namespace thead::app
