// thead session label SESSION [--jobs N] [--speech recorded|synthetic] [--boundary-model M]:
// aligns every sentence through the shared batch runner; writes labels/ID.phn (thesis phoneme
// file) and labels/ID.TextGrid. Where a sentence came with word alignments (GRID .align),
// reports how far the aligned word boundaries are from them.
#include <algorithm>
#include <cstdio>
#include <mutex>

#include "Commands.h"
#include "ConsoleProgress.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/labels/LabelFormat.h"
#include "thead/session/BatchRunner.h"
#include "thead/speech/LabelSession.h"

namespace thead::app {
namespace {

namespace fs = std::filesystem;

struct LabelArgs {
  std::string session;
  int jobs = 0;
  bool redo = false;
  std::string speech;  // empty: the session's
  std::string boundaryModel;
};

int runLabel(const LabelArgs& a) {
  core::Session session = core::Session::open(a.session);
  core::LabelSessionOptions o;
  o.jobs = a.jobs;
  o.redo = a.redo;
  o.align.boundaryModel = a.boundaryModel;
  if (!a.speech.empty()) o.speech = core::speechKindFromName(a.speech);  // checked by the option
  if (a.boundaryModel.empty())
    std::printf("aligning %s speech (the boundary model for it)\n",
                std::string(core::speechKindName(core::labelledSpeech(session, o))).c_str());
  core::LabelSessionReport report;
  {
    ConsoleProgress progress;
    report = core::labelSession(session, o, progress, printBatchFailure);
  }
  std::printf("%s\n", report.batch.summary().c_str());
  std::vector<double>& e = report.wordBoundaryErrors;
  if (!e.empty()) {
    std::sort(e.begin(), e.end());
    double mean = 0;
    for (double x : e) mean += x;
    mean /= e.size();
    std::printf("word boundaries against the recording's own alignment: %zu, mean %.1f ms, 90th percentile %.1f ms\n",
                e.size(), 1000 * mean, 1000 * e[e.size() * 9 / 10]);
  }
  return report.batch.failed > 0 ? 1 : 0;
}

}  // namespace

void addLabelSessionCommand(CLI::App& session, CommandRun& run) {
  auto a = std::make_shared<LabelArgs>();
  CLI::App* l = session.add_subcommand("label", "Align every sentence of a session (phones, syllables, words)");
  l->add_option("SESSION", a->session, "session folder")->required();
  l->add_option("--jobs", a->jobs, "parallel jobs (default: one per core)")->check(CLI::Range(0, 256));
  l->add_flag("--redo", a->redo, "align sentences labelled before again");
  l->add_option(
       "--speech", a->speech,
       "whose speech: recorded or synthetic (default: what the session says; the virtual talent's is synthetic)")
      ->check(CLI::IsMember({"recorded", "synthetic"}));
  l->add_option("--boundary-model", a->boundaryModel,
                "boundary model written by `thead align-train` (default: the built-in one for the speech)");
  l->callback([a, &run] { run = [a] { return runLabel(*a); }; });
}

}  // namespace thead::app
