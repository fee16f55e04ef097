// thead evaluate --model M (--leave-one-out | --sweep PARAM=A:B:STEP) [--sentence ID]... [--count N]
// [--plots DIR] [--dump DIR] [--final-video SESSION] [--side-by-side DIR]: the objective evaluation of unit selection
// (thesis §3.3.10, Fig. 3.10-3.15), and of the rendered video analysed back.
#include <algorithm>
#include <cmath>
#include <cstdio>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include <opencv2/core.hpp>

#include "Commands.h"
#include "ConsoleProgress.h"
#include "thead/analysis/SessionAnalysis.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/database/ModelDatabase.h"
#include "thead/mesh/HeadModelIo.h"
#include "thead/pipeline/FinalVideoCheck.h"
#include "thead/player/Preview.h"
#include "thead/plot/Chart.h"
#include "thead/session/Session.h"
#include "thead/synthesis/Evaluation.h"

namespace thead::app {
namespace {

struct EvaluateArgs {
  std::string model, plots, dumps, sweep, finalVideo, training, finalVideoDir, sideBySide, strips;
  std::string renderer = "2.5d";  // of the final video
  uint64_t stripsSeed = 0;
  int finalVideoCount = 20;
  std::vector<std::string> sentences;
  int count = 0;
  bool leaveOneOut = false;
  core::SelectionOptions options;
};

/// The sentences to evaluate: those named, or `count` spread over the model (all if 0).
std::vector<std::string> chooseSentences(const core::SelectionDatabase& db, const EvaluateArgs& a, int byDefault) {
  if (!a.sentences.empty()) return a.sentences;
  const size_t n = db.sequenceNames.size();
  const int count = a.count > 0 ? a.count : byDefault;
  const size_t want = count > 0 ? std::min<size_t>(count, n) : n;
  std::vector<std::string> ids;
  for (size_t i = 0; i < want; ++i) ids.push_back(db.sequenceNames[i * n / want]);
  return ids;
}

/// A value with `digits` decimals, "n/a" where undefined (a sentence whose mouth was not measured).
std::string number(double v, int digits) {
  if (!std::isfinite(v)) return "n/a";
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

void plotLeaveOneOut(const core::LeaveOneOutResult& r, const std::filesystem::path& file) {
  core::ChartOptions o;
  o.title = r.sentence + ": inner lip opening, recorded and synthesized (leave-one-out)";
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
    syn.pointLabels.push_back(t == 0 || r.target[t] != r.target[t - 1] ? std::string(core::phonemeName(r.target[t]))
                                                                       : "");
  }
  core::writePng(file, core::renderChart(o, {rec, syn}));
}

std::string summaryLine(const core::EvaluationReport& s) {
  char b[512];
  std::snprintf(b, sizeof b,
                "mean over %d sentences: correlation %.3f (%d with the mouth measured), RMS %.2f mm, closures hit %d "
                "of %d (%.1f%%; "
                "where the recording closes %d of %d, %.1f%%), segment %.1f frames, target cost %.3f, junction "
                "distance %.2f, %.0f graph "
                "nodes a frame; the context-mean reference correlates %.3f",
                s.sentences, s.correlation, s.correlated, s.rmsMm, s.closuresHit, s.closures, 100 * s.closureHitRate(),
                s.recordedClosuresHit, s.recordedClosures, 100 * s.recordedClosureHitRate(), s.segmentLength,
                s.targetCost, s.junctionDistance, s.graphNodesPerFrame, s.contextMeanCorrelation);
  std::string line = b;
  line += s.acousticTargets ? "; acoustic target (each sentence's own sound) in " + std::to_string(s.acousticTargets) +
                                  " of " + std::to_string(s.sentences)
                            : "; no acoustic target (the model stores no sound, or it is off)";
  return line;
}

/// The final-video figure: `finalVideoCount` of the evaluated sentences synthesized with
/// themselves left out, rendered and analysed back with the session's training
/// (FinalVideoCheck.h).
void runFinalVideo(const EvaluateArgs& a, const std::vector<std::string>& evaluated) {
#ifdef __GLIBC__
  // libx264's macroblock-tree reads memory it has not written: the videos a process encodes
  // came out differently run to run, and the figures with them. glibc handing out every
  // allocation zeroed (the complement of 0xFF) makes every run the same (docs/player.md,
  // "Repeatable figures").
  mallopt(M_PERTURB, 0xFF);
#endif
  const core::Session session = core::Session::open(a.finalVideo);
  const std::filesystem::path training =
      a.training.empty() ? session.trainingFile() : std::filesystem::path(a.training);
  core::AnalysisTraining tr = core::AnalysisTraining::read(training);
  const std::vector<glm::dvec3> pose =
      mesh::readHeadModel(mesh::genericHeadModelDir()).landmarkPositions(core::poseFeatures());
  const core::CameraIntrinsics camera = cameraOf(session);
  core::FinalVideoOptions o;
  const size_t want = std::min<size_t>(static_cast<size_t>(a.finalVideoCount), evaluated.size());
  for (size_t i = 0; i < want; ++i) o.sentences.push_back(evaluated[i * evaluated.size() / want]);
  o.synthesis.selection = a.options;
  const auto kind = core::headRendererFromName(a.renderer);
  if (!kind) throw core::DataError("--renderer must be 3d or 2.5d");
  o.synthesis.renderer = *kind;
  o.synthesis.backend = core::RendererKind::Cpu;  // the same picture on every machine
  o.workDir = a.finalVideoDir;
  o.stripsDir = a.strips;
  o.strips.orderSeed = a.stripsSeed;
  ConsoleProgress progress;
  const core::FaceModel faceModel =
      core::trainSessionFaceModel({session, tr, pose, camera}, core::RecordedKernelOptions{}, progress).model;
  const core::TalkingHead head = openTalkingHead(a.model);
  const core::FinalVideoReport r = core::checkFinalVideo(head, session, faceModel, camera, o, progress);
  std::printf("%-10s %6s %9s %9s %9s %9s %8s %8s %-10s %7s %7s %7s\n", "sentence", "frames", "r_chosen", "r_record",
              "chin_r_ch", "chin_r_rc", "chin_sd", "rec_sd", "base", "out_bg", "in_bg", "lips_rg");
  for (const auto& s : r.sentences)
    std::printf("%-10s %6d %9s %9s %9s %9s %8s %8s %-10s %7s %7s %7s\n", s.id.c_str(), s.frames,
                number(s.chosenCorrelation, 3).c_str(), number(s.recordedCorrelation, 3).c_str(),
                number(s.lowerFace.chinChosenCorrelation, 3).c_str(),
                number(s.lowerFace.chinRecordedCorrelation, 3).c_str(), number(s.lowerFace.chinSpread, 2).c_str(),
                number(s.lowerFace.recordedChinSpread, 2).c_str(), s.baseRecording.c_str(),
                number(s.lowerFace.outsideBlueCast, 1).c_str(), number(s.lowerFace.insideBlueCast, 1).c_str(),
                number(s.lowerFace.lipsRedAgainstSkin, 1).c_str());
  for (const auto& f : r.failures) std::printf("final video failed: %s\n", f.c_str());
  std::printf("%s\n%s\n%s\n%s\n", r.summary().c_str(), r.lowerFaceSummary().c_str(), r.colourSummary().c_str(),
              r.baseFrameSummary().c_str());
  if (!a.strips.empty())
    std::printf("blind strips: %zu pairs in %s (the key in key.tsv: write your guesses before reading it)\n",
                r.strips.size(), a.strips.c_str());
}

/// --side-by-side DIR: each evaluated sentence's recording beside its synthesis with itself left
/// out, as DIR/ID.mp4 with the recording's sound (what thead-preview's comparison exports), from
/// the leave-one-out just made. A sentence that fails is told and the rest go on.
void runSideBySide(const EvaluateArgs& a, const std::vector<core::LeaveOneOutResult>& evaluated) {
  const core::TalkingHead head = openTalkingHead(a.model);
  std::filesystem::create_directories(a.sideBySide);
  int failed = 0;
  for (const auto& r : evaluated) {
    const std::string& id = r.sentence;
    const std::filesystem::path out = std::filesystem::path(a.sideBySide) / (id + ".mp4");
    try {
      const core::RecordingComparison c = core::compareWithRecording(head, r);
      core::NullProgress quiet;
      const core::ComparisonVideoReport r = core::writeComparisonVideo(head, c, out, quiet);
      std::printf("side by side: %s (%lld frames at %g fps, %s)\n", out.string().c_str(),
                  static_cast<long long>(r.frames), r.fps, c.soundNote.c_str());
    } catch (const core::Error& e) {
      ++failed;
      std::printf("side by side of %s failed: %s\n", id.c_str(), e.what());
    }
  }
  if (failed) std::printf("side by side: %d of %zu sentences failed\n", failed, evaluated.size());
}

int runLeaveOneOut(const EvaluateArgs& a, const core::SelectionDatabase& db) {
  const std::vector<std::string> ids = chooseSentences(db, a, 0);
  if (!a.plots.empty()) std::filesystem::create_directories(a.plots);
  if (!a.dumps.empty()) std::filesystem::create_directories(a.dumps);
  std::vector<core::LeaveOneOutResult> all;
  std::printf("%-10s %6s %7s %7s %9s %8s %9s\n", "sentence", "frames", "corr", "rms_mm", "closures", "seg_len",
              "target_c");
  for (const auto& id : ids) {
    core::LeaveOneOutResult r = core::leaveOneOut(db, id, a.options, !a.dumps.empty());
    std::printf("%-10s %6zu %7s %7s %5d/%-3d %8.1f %9.3f\n", id.c_str(), r.target.size(),
                number(r.correlation, 3).c_str(), number(r.rmsMm, 2).c_str(), r.closuresHit, r.closures,
                r.averageSegmentLength, r.averageTargetCost);
    if (!r.missedClosures.empty()) {
      std::printf("           closures missed at frame");
      for (int f : r.missedClosures) std::printf(" %d", f);
      std::printf("\n");
    }
    if (!a.dumps.empty()) core::writeTextFile(std::filesystem::path(a.dumps) / (id + ".tsv"), r.pathTsv);
    if (!a.plots.empty()) plotLeaveOneOut(r, std::filesystem::path(a.plots) / (id + ".png"));
    r.pathTsv.clear();
    all.push_back(std::move(r));
  }
  if (!all.empty()) std::printf("%s\n", summaryLine(core::summarize(all)).c_str());
  if (!a.finalVideo.empty()) runFinalVideo(a, ids);
  if (!a.sideBySide.empty()) runSideBySide(a, all);
  return 0;
}

/// "PARAM=A:B:STEP" -> parameter and values A, A + STEP, ... <= B.
std::pair<core::SweepParameter, std::vector<double>> parseSweep(const std::string& text) {
  const size_t eq = text.find('=');
  if (eq == std::string::npos)
    throw core::DataError("--sweep takes PARAM=A:B:STEP, e.g. skip=0.01:0.2:0.01 (got \"" + text + "\")");
  const core::SweepParameter p = core::sweepParameterFromName(text.substr(0, eq));
  double lo = 0, hi = 0, step = 0;
  char tail = 0;
  if (std::sscanf(text.c_str() + eq + 1, "%lf:%lf:%lf%c", &lo, &hi, &step, &tail) != 3 || !(step > 0) || !(hi >= lo))
    throw core::DataError("--sweep " + text + ": the range is A:B:STEP with A <= B and STEP > 0");
  std::vector<double> values;
  for (int i = 0; lo + i * step <= hi + step * 1e-6; ++i) values.push_back(lo + i * step);
  if (values.size() > 200) throw core::DataError("--sweep " + text + ": more than 200 values; take a larger step");
  return {p, values};
}

/// The thesis's figures: the evaluators against the parameter, one panel each.
void plotSweep(core::SweepParameter p, const std::vector<core::SweepPoint>& points, const std::filesystem::path& file) {
  struct Panel {
    const char* title;
    double (*value)(const core::EvaluationReport&);
  };
  const Panel panels[] = {
      {"average segment length (frames)", [](const core::EvaluationReport& s) { return s.segmentLength; }},
      {"average visual distance at junctions", [](const core::EvaluationReport& s) { return s.junctionDistance; }},
      {"average target cost", [](const core::EvaluationReport& s) { return s.targetCost; }},
      {"graph size (nodes per frame)", [](const core::EvaluationReport& s) { return s.graphNodesPerFrame; }},
      {"mouth-height correlation (leave-one-out)", [](const core::EvaluationReport& s) { return s.correlation; }},
      {"closure hit rate", [](const core::EvaluationReport& s) { return s.closureHitRate(); }},
  };
  std::vector<cv::Mat> rows;
  for (size_t i = 0; i < std::size(panels); i += 2) {
    cv::Mat pair[2];
    for (size_t k = 0; k < 2; ++k) {
      core::ChartOptions o;
      o.width = 600, o.height = 380;
      o.title = panels[i + k].title;
      o.xLabel = std::string(core::sweepParameterName(p));
      core::ChartSeries s;
      s.color = core::paletteColor(i + k);
      for (const auto& pt : points) s.x.push_back(pt.value), s.y.push_back(panels[i + k].value(pt.summary));
      pair[k] = core::renderChart(o, {s});
    }
    cv::Mat row;
    cv::hconcat(pair[0], pair[1], row);
    rows.push_back(row);
  }
  cv::Mat all;
  cv::vconcat(rows, all);
  core::writePng(file, all);
}

int runSweep(const EvaluateArgs& a, const core::SelectionDatabase& db) {
  auto [parameter, values] = parseSweep(a.sweep);
  const std::vector<std::string> ids = chooseSentences(db, a, 20);  // the thesis used 20 sentences
  const std::string name(core::sweepParameterName(parameter));
  std::printf("sweep of %s over %zu values, leave-one-out of %zu sentences each\n", name.c_str(), values.size(),
              ids.size());
  ConsoleProgress progress;
  const std::vector<core::SweepPoint> points = core::sweep(db, ids, parameter, values, a.options, progress);
  std::string tsv = name +
                    "\tsentences\tcorrelation\trms_mm\tclosure_hit_rate\trecorded_closure_hit_rate\tsegment_length\t"
                    "junction_distance\ttarget_cost\tgraph_nodes_per_frame\n";
  for (const auto& pt : points) {
    const auto& s = pt.summary;
    char line[400];
    std::snprintf(line, sizeof line, "%g\t%d\t%.4f\t%.3f\t%.4f\t%.4f\t%.3f\t%.4f\t%.4f\t%.1f\n", pt.value, s.sentences,
                  s.correlation, s.rmsMm, s.closureHitRate(), s.recordedClosureHitRate(), s.segmentLength,
                  s.junctionDistance, s.targetCost, s.graphNodesPerFrame);
    tsv += line;
  }
  std::printf("%s", tsv.c_str());
  if (!a.plots.empty()) {
    std::filesystem::create_directories(a.plots);
    const std::filesystem::path base = std::filesystem::path(a.plots) / ("sweep-" + name);
    core::writeTextFile(base.string() + ".tsv", tsv);
    plotSweep(parameter, points, base.string() + ".png");
    std::printf("table: %s.tsv\nplots: %s.png\n", base.string().c_str(), base.string().c_str());
  }
  return 0;
}

int runEvaluate(const EvaluateArgs& a) {
  if (a.leaveOneOut == !a.sweep.empty())
    throw core::DataError("say what to evaluate: --leave-one-out, or --sweep PARAM=A:B:STEP");
  if (!a.finalVideo.empty() && !a.leaveOneOut) throw core::DataError("--final-video goes with --leave-one-out");
  if (!a.sideBySide.empty() && !a.leaveOneOut) throw core::DataError("--side-by-side goes with --leave-one-out");
  std::string why;
  if (!a.options.isValid(&why)) throw core::DataError("evaluate: " + why);
  core::ModelDatabase model = core::ModelDatabase::open(a.model);
  const core::SelectionDatabase db = core::SelectionDatabase::fromModel(model);
  return a.leaveOneOut ? runLeaveOneOut(a, db) : runSweep(a, db);
}

}  // namespace

void addEvaluateCommand(CLI::App& app, CommandRun& run) {
  auto a = std::make_shared<EvaluateArgs>();
  CLI::App* e = app.add_subcommand(
      "evaluate", "Objective evaluation of unit selection (leave-one-out and parameter sweeps, §3.3.10)");
  e->add_option("--model", a->model, "talent model folder")->required();
  e->add_flag(
      "--leave-one-out", a->leaveOneOut,
      "synthesize each sentence from its labels (and its own sound, where the model stores it: the acoustic target) "
      "with the rest of the database");
  e->add_option(
      "--sweep", a->sweep,
      "PARAM=A:B:STEP: leave-one-out at each value of skip, visual, concat, target, alpha, context, mincost, maxcost, "
      "minlen, maxlen, dbsize, closure, closed, trajectory, acoustic (the acoustic share), neighbours (acoustic), "
      "acoustic-trajectory (its weight) or continuations");
  e->add_option("--sentence", a->sentences, "only this sentence (repeatable)");
  e->add_option("--count", a->count, "this many sentences spread over the model (default: all; 20 for a sweep)")
      ->check(CLI::Range(1, 100000));
  e->add_option("--plots", a->plots, "write the mouth-height plots (or the sweep's table and plots) as PNG here");
  e->add_option("--dump", a->dumps, "write each sentence's best path (Fig. 3.7) as TSV here");
  e->add_option("--final-video", a->finalVideo,
                "SESSION: after the leave-one-out, synthesize sentences of this (the model's) session with themselves "
                "left out, render them to MP4 and analyse the MP4 with the session's training: its opening against "
                "the chosen samples' and the recording's, and the lower face (the chin against the chosen samples' "
                "and the recording's; light and detail across the mouth mask's border against the recording's), "
                "and base frames drawn alone against their recordings (what the backdrop shows beyond the crop)");
  e->add_option("--final-video-count", a->finalVideoCount,
                "sentences for --final-video, spread over those evaluated (default 20)")
      ->check(CLI::Range(1, 100000));
  e->add_option("--training", a->training,
                "with --final-video: the analysis training file (default: SESSION/analysis-training.json)");
  e->add_option("--side-by-side", a->sideBySide,
                "DIR: with --leave-one-out, write each sentence's recording beside its synthesis (itself left out) as "
                "DIR/ID.mp4, with the recording's sound where the model's session is still where it was built");
  e->add_option("--final-video-dir", a->finalVideoDir, "with --final-video: keep the videos in this folder");
  e->add_option(
      "--strips", a->strips,
      "DIR: with --final-video, blind strips to judge by eye: per sentence DIR/pair-NN.png, ten frames of the "
      "lower face 160 ms apart from the synthesis and from the recording, one above the other in random "
      "order; which is which in DIR/key.tsv");
  e->add_option("--renderer", a->renderer,
                "with --final-video: 2.5d (recorded base frames, default) or 3d (the head model in a recorded scene, "
                "synthetic head motion; drawn by the CPU rasterizer)");
  e->add_option("--strips-seed", a->stripsSeed,
                "with --strips: another value draws other orders for the same videos, and other frames: each "
                "pair's strips start at a moment drawn after 0.4 s (default 0: 0.4 s in)");
  addSelectionOptions(e, a->options);
  e->callback([a, &run] { run = [a] { return runEvaluate(*a); }; });
}

}  // namespace thead::app
