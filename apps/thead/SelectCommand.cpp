// thead select --model M (TEXT | --phonemes FILE) [--dump OUT.tsv] [-o SCRIPT.json]: unit
// selection for the mouth (thesis §3.3), with the dump of the best path of Fig. 3.7.
#include <chrono>
#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

#include "Commands.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/database/ModelDatabase.h"
#include "thead/labels/LabelFormat.h"
#include "thead/speech/Tts.h"
#include "thead/synthesis/AnimationScript.h"
#include "thead/synthesis/PathTable.h"
#include "thead/synthesis/SearchSettings.h"
#include "thead/synthesis/UnitSelection.h"

namespace thead::app {
namespace {

struct SelectArgs {
  std::string model, text, phonemes, dump, out;
  core::SelectionOptions options;
  core::TransitionOptions transitions;
};

std::string name(core::Phoneme p) { return std::string(core::phonemeName(p)); }

int runSelect(const SelectArgs& a) {
  std::string why;
  if (!a.options.isValid(&why) || !a.transitions.isValid(&why)) throw core::DataError("select: " + why);
  if (a.text.empty() == a.phonemes.empty())
    throw core::DataError("give the text to say, or --phonemes FILE (one of the two)");
  core::LabelTimeline timeline = a.phonemes.empty() ? core::synthesize(a.text).timeline : core::readLabels(a.phonemes);
  core::ModelDatabase model = core::ModelDatabase::open(a.model);
  core::SelectionDatabase db = core::SelectionDatabase::fromModel(model);
  std::vector<core::Phoneme> target = core::targetPhonemes(timeline, db.fps);  // searched at the recorded rate
  auto t0 = std::chrono::steady_clock::now();
  core::SelectionResult r = core::selectUnits(db, target, a.options);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const std::vector<std::string>& sentenceOf = db.sequenceNames;
  if (!a.dump.empty()) core::writeTextFile(a.dump, core::bestPathTsv(db, r));
  if (!a.out.empty()) {
    nlohmann::ordered_json j;
    j["format"] = "thead-animation-script";
    j["version"] = 1;
    j["model"] = a.model;
    j["fps"] = a.transitions.outputFps > 0 ? a.transitions.outputFps : db.fps;
    j["recorded_fps"] = db.fps;
    nlohmann::ordered_json frames = nlohmann::ordered_json::array();
    const std::vector<core::ScriptFrame> script = core::makeAnimationScript(db, r, a.transitions);
    for (size_t t = 0; t < script.size(); ++t) {
      const auto& f = r.path[script[t].step];
      nlohmann::ordered_json row{{"frame", t},
                                 {"step", script[t].step},
                                 {"target", name(f.target)},
                                 {"sentence", sentenceOf[f.sequence]},
                                 {"sample_frame", f.frame},
                                 {"frame_id", db.frameId[f.entry]}};
      if (script[t].blend >= 0) {
        row["blend_sentence"] = sentenceOf[db.sequence[script[t].blend]];
        row["blend_sample_frame"] = db.frame[script[t].blend];
        row["blend_frame_id"] = db.frameId[script[t].blend];
        row["blend"] = script[t].factor;
      }
      frames.push_back(row);
    }
    j["frames"] = frames;
    core::writeTextFile(a.out, j.dump(1) + "\n");
  }
  std::printf(
      "%zu frames at %.0f fps from %zu samples: %d segments (%.1f frames on average), mean target cost %.3f, %lld "
      "graph nodes, "
      "searched in %.1f ms\n",
      r.path.size(), db.fps, db.size(), r.segments(), r.averageSegmentLength(), r.averageTargetCost(),
      static_cast<long long>(r.graphNodes), ms);
  if (!a.dump.empty()) std::printf("best path: %s\n", a.dump.c_str());
  if (!a.out.empty()) std::printf("animation script: %s\n", a.out.c_str());
  return 0;
}

}  // namespace

void addSelectionOptions(CLI::App* c, core::SelectionOptions& o, core::TransitionOptions* transitions) {
  // The defaults the help names are the options' own.
  const core::SelectionOptions d;
  // First, so that flags given with it override the file's values.
  c->add_option_function<std::string>(
      "--settings",
      [&o, transitions](const std::string& file) {
        core::SearchSettings s{o, transitions ? *transitions : core::TransitionOptions{}};
        core::readSearchSettings(file, s);
        o = s.selection;
        if (transitions) *transitions = s.transitions;
      },
      "search settings file (JSON, as thead-preview saves it); flags given with it override its values");
  auto num = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return std::string(b);
  };
  c->add_option("--skip-weight", o.skipBase,
                "w1 of the skip cost (Eq. 3-6, Fig. 3.10; default " + num(d.skipBase) + ")");
  c->add_option(
      "--visual-weight", o.visualWeight,
      "weight of the visual distance in the concatenation cost (Fig. 3.11; default " + num(d.visualWeight) + ")");
  c->add_option("--concat-weight", o.concatWeight, "WCC (Eq. 3-7, default " + num(d.concatWeight) + ")");
  c->add_option("--target-weight", o.targetWeight, "WTC (Eq. 3-7, default " + num(d.targetWeight) + ")");
  c->add_option("--alpha", o.alpha, "decay of the context weights (Eq. 3-1, default " + num(d.alpha) + ")");
  c->add_option_function<int>(
      "--context", [&o](int v) { o.nl = o.nr = v; },
      "context extent nl = nr, frames (Eq. 3-1, default " + std::to_string(d.nl) + ")");
  c->add_option("--minlen", o.minLen,
                "beam: fewest candidates per frame (Eq. 3-3, default " + std::to_string(d.minLen) + ")");
  c->add_option("--maxlen", o.maxLen,
                "beam: most candidates per frame (Eq. 3-3, default " + std::to_string(d.maxLen) + ")");
  c->add_option("--mincost", o.minCost, "beam: mincost (Eq. 3-3, default " + num(d.minCost) + ")");
  c->add_option("--maxcost", o.maxCost, "beam: maxcost (Eq. 3-3, default " + num(d.maxCost) + ")");
  c->add_flag_function(
      "--block-distance", [&o](int64_t) { o.distance = core::VisualDistance::Block; },
      "block distance (Eq. 3-5) instead of Euclidean");
  c->add_option("--closure-penalty", o.closurePenalty,
                "cost of an m, b, p passed with open lips (default " + num(d.closurePenalty) + "; 0: no constraint)");
  c->add_option("--closed-mm", o.closedMm,
                "an opening at most this is closed lips, mm (default " + num(d.closedMm) + ")");
  c->add_option("--trajectory-weight", o.trajectoryWeight,
                "cost per mm a candidate's lip opening is off the mean of its context (beyond the thesis; default " +
                    num(d.trajectoryWeight) + ", 0: off)");
  c->add_option("--acoustic-neighbours", o.acousticNeighbours,
                "acoustic target: the trajectory from this many database frames that sounded most like the target's "
                "recorded audio (beyond the thesis; default " +
                    std::to_string(d.acousticNeighbours) + ", 0: off; only with audio of the talent)")
      ->check(CLI::Range(0, 1000));
  c->add_option(
       "--acoustic-share", o.acousticShare,
       "acoustic target: its share of the trajectory against the context mean (default " + num(d.acousticShare) + ")")
      ->check(CLI::Range(0.0, 1.0));
  c->add_option("--acoustic-trajectory-weight", o.acousticTrajectoryWeight,
                "acoustic target: cost per mm a candidate's lip opening is off it (default " +
                    num(d.acousticTrajectoryWeight) + "; 0: off)");
  c->add_option("--continuations", o.continuations,
                "the recorded successors of this many best partial paths join each frame's beam (beyond the thesis; "
                "default " +
                    std::to_string(d.continuations) + ", 0: the thesis's beam)")
      ->check(CLI::Range(0, 1000));
  c->add_option_function<std::string>(
      "--kernels",
      [&o](const std::string& v) {
        const auto k = core::selectionKernelsFromName(v);
        if (!k) throw CLI::ValidationError("--kernels", "best, avx512 or plain, not \"" + v + "\"");
        o.kernels = *k;
      },
      "the search's vector kernels: best (default), avx512 or plain (the same paths; for comparisons)");
}

void addSelectCommand(CLI::App& app, CommandRun& run) {
  auto a = std::make_shared<SelectArgs>();
  CLI::App* s =
      app.add_subcommand("select", "Unit selection: choose a mouth sample for every frame of a target (Viterbi, §3.3)");
  s->add_option("--model", a->model, "talent model folder (thead build-db)")->required();
  s->add_option("TEXT", a->text, "text to say (through TTS)");
  s->add_option("--phonemes", a->phonemes, "target phoneme labels instead (any label format)");
  s->add_option("--dump", a->dump, "write the best path (Fig. 3.7) as TSV");
  s->add_option("-o,--output", a->out, "write the animation script (JSON)");
  s->add_option("--fps", a->transitions.outputFps,
                "frame rate of the animation script (default 30; the search runs at the recorded rate)");
  addSelectionOptions(s, a->options);
  s->callback([a, &run] { run = [a] { return runSelect(*a); }; });
}

}  // namespace thead::app
