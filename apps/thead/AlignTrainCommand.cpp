// thead align-train -o MODEL [--sentences FILE] [--voices LIST] [--reference DIR ...]
// Learns the aligner's boundary model from TTS speech (known timelines) and hand-labelled
// recordings, and reports how it moves the boundaries of its own training material.
#include <cstdio>

#include "Commands.h"
#include "ConsoleProgress.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/speech/AlignmentEvaluation.h"
#include "thead/speech/BoundaryCorpus.h"
#include "thead/speech/BoundaryModel.h"

namespace thead::app {
namespace {

struct TrainArgs {
  std::string out, sentences;
  std::vector<std::string> voices, references;
  core::BoundaryCorpusOptions corpus;
  core::BoundaryTrainOptions train;
  bool crossValidate = false, noWarps = false;
};

/// The cross-validation's table: per left-out folder, then pooled.
void printCrossValidation(const core::BoundaryCrossValidation& cv) {
  std::printf("cross-validation, each folder of recordings left out of the training in turn (within 20 ms):\n");
  std::printf("  %-24s %9s %10s %9s %9s\n", "left out", "sentences", "boundaries", "decoder", "refined");
  auto row = [](const std::string& name, int sentences, const core::AlignmentEvaluation& d,
                const core::AlignmentEvaluation& r) {
    std::printf("  %-24s %9d %10zu %8.1f%% %8.1f%%\n", name.c_str(), sentences, r.all.count(),
                100 * d.all.within(0.020), 100 * r.all.within(0.020));
  };
  int total = 0;
  for (const auto& f : cv.folds) {
    row(f.group, f.sentences, f.decoder, f.refined);
    total += f.sentences;
  }
  row("all", total, cv.decoder, cv.refined);
  std::printf("refined, all folders:\n%s", cv.refined.report().c_str());
}

/// Boundaries within 20 ms of the corpus's references, before and after a model.
void report(const core::BoundaryCorpus& c, const core::BoundaryModel& m) {
  core::AlignmentEvaluation tts[2], ref[2];
  for (size_t i = 0; i < c.sentences.size(); ++i) {
    const core::BoundaryTrainingSentence& s = c.sentences[i];
    core::Tier refined = s.decoded;
    m.refine(refined, core::boundaryCepstra(s.audio));
    auto* pair = i < static_cast<size_t>(c.ttsSentences) ? tts : ref;  // the TTS sentences come first
    pair[0].add(core::evaluateAlignment(s.reference, s.referenceSet, s.decoded, core::PhoneSet::Cmu));
    pair[1].add(core::evaluateAlignment(s.reference, s.referenceSet, refined, core::PhoneSet::Cmu));
  }
  auto line = [](const char* what, const core::AlignmentEvaluation* e) {
    if (e[0].all.count() == 0) return;
    std::printf("%s: %zu boundaries, within 20 ms %.1f%% -> %.1f%%, mean absolute error %.1f -> %.1f ms\n", what,
                e[0].all.count(), 100 * e[0].all.within(0.020), 100 * e[1].all.within(0.020),
                1000 * e[0].all.meanAbsError(), 1000 * e[1].all.meanAbsError());
  };
  line("TTS speech (training material)", tts);
  line("recordings (training material)", ref);
}

int runTrain(TrainArgs a) {
  if (!a.sentences.empty()) {
    a.corpus.ttsSentences = core::sentenceLines(core::readTextFile(a.sentences).utf8);
    if (a.corpus.ttsSentences.empty()) throw core::DataError("no sentences", core::ErrorContext::inFile(a.sentences));
  }
  if (!a.voices.empty()) {
    a.corpus.voices.clear();
    for (const auto& v : a.voices) {
      if (v.empty()) continue;
      auto voice = core::ttsVoiceFromName(v);
      if (!voice) throw core::DataError("unknown voice \"" + v + "\" (kal16, slt, rms, awb)");
      a.corpus.voices.push_back(*voice);
    }
  }
  for (const auto& r : a.references) a.corpus.referenceFolders.emplace_back(r);
  if (a.noWarps) a.corpus.referenceWarps.clear();
  std::string why;
  if (!a.corpus.isValid(&why) || !a.train.isValid(&why)) throw core::DataError("align-train: " + why);

  core::BoundaryCorpus corpus;
  {
    ConsoleProgress progress;
    corpus = core::collectBoundaryCorpus(a.corpus, progress);
  }
  for (const auto& p : corpus.problems) std::fprintf(stderr, "left out: %s\n", p.c_str());
  std::printf("corpus: %d TTS sentences, %d recordings and %d warped copies (%zu left out)\n", corpus.ttsSentences,
              corpus.referenceSentences, corpus.warpedSentences, corpus.problems.size());
  if (a.crossValidate) {
    ConsoleProgress progress;
    core::BoundaryCrossValidation cv = core::crossValidateBoundaryModel(corpus, a.train, progress);
    if (cv.cancelled) return 1;
    printCrossValidation(cv);
  }
  core::BoundaryTrainReport r;
  {
    ConsoleProgress progress;
    r = core::trainBoundaryModel(corpus.sentences, a.train, progress);
  }
  std::printf("trained on %d boundaries (%d lay beyond the %.0f ms window), loss %.3f\n", r.examples, r.outsideWindow,
              1000 * a.train.searchSeconds, r.finalLoss);
  report(corpus, r.model);
  core::writeTextFile(a.out, r.model.serialize());
  std::printf("wrote %s\n", a.out.c_str());
  return 0;
}

}  // namespace

void addAlignTrainCommand(CLI::App& app, CommandRun& run) {
  auto a = std::make_shared<TrainArgs>();
  CLI::App* c = app.add_subcommand("align-train",
                                   "Learn the aligner's boundary model from TTS speech and hand-labelled recordings");
  c->add_option("-o,--output", a->out, "model file to write (load it with `thead align --boundary-model`)")->required();
  c->add_option("--sentences", a->sentences, "text file, a sentence a line, for the TTS voices (default: built in)");
  c->add_option("--voices", a->voices, "TTS voices to speak them (default: kal16 slt rms awb; none: \"\")")
      ->delimiter(',');
  c->add_option("--reference", a->references,
                "folder of hand-labelled recordings: audio + .txt transcript + .phn/.TextGrid (repeatable)")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  c->add_option("--reference-weight", a->corpus.referenceWeight, "weight of a hand-labelled boundary (default 3)");
  c->add_option("--reference-warps", a->corpus.referenceWarps,
                "warp factors for copies of each recording (sample rate x f; default 0.9,0.95,1.05,1.1)")
      ->delimiter(',');
  c->add_flag("--no-reference-warps", a->noWarps, "no warped copies of the recordings");
  c->add_flag("--cross-validate", a->crossValidate,
              "first leave each folder of recordings (a speaker) out of the training in turn and score it");
  c->add_option("--hidden", a->train.hidden, "hidden units of the scorer (default 48)");
  c->add_option("--epochs", a->train.epochs, "passes over the boundaries (default 40)");
  c->add_option("--seed", a->train.seed, "seed of the initial weights and the order (default 1)");
  c->add_flag("--keep-silence-stop", a->train.keepSilenceStop,
              "the model leaves boundaries from silence into a stop where the decoder put them (for recorded speech)");
  c->callback([a, &run] { run = [a] { return runTrain(*a); }; });
}

}  // namespace thead::app
