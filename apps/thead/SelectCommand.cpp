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
#include "thead/synthesis/UnitSelection.h"

namespace thead::app {
namespace {

struct SelectArgs {
  std::string model, text, phonemes, dump, out;
  core::SelectionOptions options;
};

std::string name(core::Phoneme p) { return std::string(core::phonemeName(p)); }

/// The phonemes before and after frame t's segment in a per-frame phoneme list.
std::string triphone(const std::vector<core::Phoneme>& p, size_t t) {
  size_t a = t, b = t;
  while (a > 0 && p[a - 1] == p[t]) --a;
  while (b + 1 < p.size() && p[b + 1] == p[t]) ++b;
  return (a > 0 ? name(p[a - 1]) : "sil") + "-" + name(p[t]) + "+" + (b + 1 < p.size() ? name(p[b + 1]) : "sil");
}

int runSelect(const SelectArgs& a) {
  std::string why;
  if (!a.options.isValid(&why)) throw core::DataError("select: " + why);
  if (a.text.empty() == a.phonemes.empty()) throw core::DataError("give the text to say, or --phonemes FILE (one of the two)");
  core::LabelTimeline timeline = a.phonemes.empty() ? core::synthesize(a.text).timeline : core::readLabels(a.phonemes);
  core::ModelDatabase model = core::ModelDatabase::open(a.model);
  core::SelectionDatabase db = core::SelectionDatabase::fromModel(model);
  std::vector<core::Phoneme> target = core::targetPhonemes(timeline, a.options.fps);
  auto t0 = std::chrono::steady_clock::now();
  core::SelectionResult r = core::selectUnits(db, target, a.options);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const std::vector<std::string>& sentenceOf = db.sequenceNames;
  {
    if (!a.dump.empty()) {
      std::vector<core::Phoneme> dbPhonemes(db.phoneme.size());
      for (size_t e = 0; e < db.size(); ++e) dbPhonemes[e] = static_cast<core::Phoneme>(db.phoneme[e]);
      std::string tsv = "frame\ttarget\tchosen\taccumulated\ttarget_cost\tconcat_cost\tsentence\tsample_frame\n";
      for (size_t t = 0; t < r.path.size(); ++t) {
        const auto& f = r.path[t];
        // The chosen sample's triphone within its own sentence.
        size_t lo = f.entry, hi = f.entry;
        while (lo > 0 && db.sequence[lo - 1] == db.sequence[f.entry]) --lo;
        while (hi + 1 < db.size() && db.sequence[hi + 1] == db.sequence[f.entry]) ++hi;
        std::vector<core::Phoneme> own(dbPhonemes.begin() + lo, dbPhonemes.begin() + hi + 1);
        char line[256];
        std::snprintf(line, sizeof line, "%zu\t%s\t%s\t%.4f\t%.4f\t%.4f\t%s\t%d\n", t, triphone(target, t).c_str(),
                      triphone(own, f.entry - lo).c_str(), f.accumulated, f.targetCost, f.concatCost, sentenceOf[f.sequence].c_str(), f.frame);
        tsv += line;
      }
      core::writeTextFile(a.dump, tsv);
    }
  }
  if (!a.out.empty()) {
    nlohmann::ordered_json j;
    j["format"] = "thead-animation-script";
    j["version"] = 1;
    j["model"] = a.model;
    j["fps"] = a.options.fps;
    nlohmann::ordered_json frames = nlohmann::ordered_json::array();
    const std::vector<core::ScriptFrame> script = core::makeAnimationScript(db, r, core::TransitionOptions{});
    for (size_t t = 0; t < r.path.size(); ++t) {
      const auto& f = r.path[t];
      nlohmann::ordered_json row{{"frame", t}, {"target", name(f.target)}, {"sentence", sentenceOf[f.sequence]}, {"sample_frame", f.frame},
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
  std::printf("%zu frames at %.0f fps from %zu samples: %d segments (%.1f frames on average), mean target cost %.3f, %lld graph nodes, "
              "searched in %.1f ms\n",
              r.path.size(), a.options.fps, db.size(), r.segments(), r.averageSegmentLength(), r.averageTargetCost(),
              static_cast<long long>(r.graphNodes), ms);
  if (!a.dump.empty()) std::printf("best path: %s\n", a.dump.c_str());
  if (!a.out.empty()) std::printf("animation script: %s\n", a.out.c_str());
  return 0;
}

}  // namespace

void addSelectCommand(CLI::App& app, CommandRun& run) {
  auto a = std::make_shared<SelectArgs>();
  CLI::App* s = app.add_subcommand("select", "Unit selection: choose a mouth sample for every frame of a target (Viterbi, §3.3)");
  s->add_option("--model", a->model, "talent model folder (thead build-db)")->required();
  s->add_option("TEXT", a->text, "text to say (through TTS)");
  s->add_option("--phonemes", a->phonemes, "target phoneme labels instead (any label format)");
  s->add_option("--dump", a->dump, "write the best path (Fig. 3.7) as TSV");
  s->add_option("-o,--output", a->out, "write the animation script (JSON)");
  s->add_option("--fps", a->options.fps, "output frame rate (default 30)");
  s->add_option("--skip-weight", a->options.skipBase, "w1 of the skip cost (Eq. 3-6, default 0.05)");
  s->add_option("--concat-weight", a->options.concatWeight, "WCC (Eq. 3-7, default 1)");
  s->add_option("--maxlen", a->options.maxLen, "beam: most candidates per frame (default 65)");
  s->callback([a, &run] { run = [a] { return runSelect(*a); }; });
}

}  // namespace thead::app
