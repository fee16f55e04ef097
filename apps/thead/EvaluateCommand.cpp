// thead evaluate --model M --leave-one-out [--sentence ID]... [--count N] [--plots DIR]: the
// objective evaluation of unit selection (thesis §3.3.10, Fig. 3.15).
#include <cmath>
#include <cstdio>

#include "Commands.h"
#include "thead/base/Error.h"
#include "thead/database/ModelDatabase.h"
#include "thead/plot/Chart.h"
#include "thead/synthesis/Evaluation.h"

namespace thead::app {
namespace {

struct EvaluateArgs {
  std::string model, plots;
  std::vector<std::string> sentences;
  int count = 0;
  bool leaveOneOut = false;
  core::SelectionOptions options;
};

int runEvaluate(const EvaluateArgs& a) {
  if (!a.leaveOneOut) throw core::DataError("say what to evaluate: --leave-one-out");
  core::ModelDatabase model = core::ModelDatabase::open(a.model);
  core::SelectionDatabase db = core::SelectionDatabase::fromModel(model);
  std::vector<std::string> ids = a.sentences;
  if (ids.empty()) {
    const size_t n = db.sequenceNames.size();
    const size_t want = a.count > 0 ? std::min<size_t>(a.count, n) : n;
    for (size_t i = 0; i < want; ++i) ids.push_back(db.sequenceNames[i * n / want]);
  }
  if (!a.plots.empty()) std::filesystem::create_directories(a.plots);
  double corr = 0, rms = 0, seg = 0, tc = 0, junction = 0;
  int closures = 0, hits = 0, n = 0;
  std::printf("%-10s %6s %7s %7s %9s %8s %9s\n", "sentence", "frames", "corr", "rms_mm", "closures", "seg_len", "target_c");
  for (const auto& id : ids) {
    core::LeaveOneOutResult r = core::leaveOneOut(db, id, a.options);
    std::printf("%-10s %6zu %7.3f %7.2f %5d/%-3d %8.1f %9.3f\n", id.c_str(), r.target.size(), r.correlation, r.rmsMm, r.closuresHit,
                r.closures, r.averageSegmentLength, r.averageTargetCost);
    corr += r.correlation, rms += r.rmsMm, seg += r.averageSegmentLength, tc += r.averageTargetCost, junction += r.averageJunctionDistance;
    closures += r.closures, hits += r.closuresHit, ++n;
    if (!a.plots.empty()) {
      core::ChartOptions o;
      o.title = id + ": inner lip opening, recorded and synthesized (leave-one-out)";
      o.xLabel = "frame";
      o.yLabel = "opening (mm)";
      core::ChartSeries rec, syn;
      rec.name = "recorded";
      syn.name = "synthesized";
      syn.color = core::paletteColor(1);
      rec.markers = syn.markers = false;
      for (size_t t = 0; t < r.target.size(); ++t) {
        rec.x.push_back(static_cast<double>(t)), rec.y.push_back(std::isfinite(r.recorded[t]) ? r.recorded[t] : 0);
        syn.x.push_back(static_cast<double>(t)), syn.y.push_back(std::isfinite(r.synthesized[t]) ? r.synthesized[t] : 0);
        if (t == 0 || r.target[t] != r.target[t - 1]) syn.pointLabels.push_back(std::string(core::phonemeName(r.target[t])));
        else syn.pointLabels.push_back("");
      }
      core::writePng(std::filesystem::path(a.plots) / (id + ".png"), core::renderChart(o, {rec, syn}));
    }
  }
  if (n)
    std::printf("mean over %d sentences: correlation %.3f, RMS %.2f mm, closures hit %d of %d (%.1f%%), segment %.1f frames, "
                "target cost %.3f, junction distance %.2f\n",
                n, corr / n, rms / n, hits, closures, closures ? 100.0 * hits / closures : 100.0, seg / n, tc / n, junction / n);
  return 0;
}

}  // namespace

void addEvaluateCommand(CLI::App& app, CommandRun& run) {
  auto a = std::make_shared<EvaluateArgs>();
  CLI::App* e = app.add_subcommand("evaluate", "Objective evaluation of unit selection (leave-one-out, §3.3.10)");
  e->add_option("--model", a->model, "talent model folder")->required();
  e->add_flag("--leave-one-out", a->leaveOneOut, "synthesize each sentence from its labels with the rest of the database");
  e->add_option("--sentence", a->sentences, "only this sentence (repeatable)");
  e->add_option("--count", a->count, "this many sentences spread over the model (default: all)")->check(CLI::Range(1, 100000));
  e->add_option("--plots", a->plots, "write each sentence's recorded and synthesized opening as PNG here");
  e->add_option("--skip-weight", a->options.skipBase, "w1 of the skip cost (Eq. 3-6, default 0.05)");
  e->add_option("--concat-weight", a->options.concatWeight, "WCC (Eq. 3-7, default 1)");
  e->callback([a, &run] { run = [a] { return runEvaluate(*a); }; });
}

}  // namespace thead::app
