// thead align AUDIO TRANSCRIPT -o OUT.phn [--textgrid OUT.TextGrid]
// thead align-eval REF HYP   (files, or folders paired by file name)
#include <chrono>
#include <cstdio>

#include "Commands.h"
#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/labels/LabelFormat.h"
#include "thead/speech/Aligner.h"
#include "thead/speech/AlignmentEvaluation.h"

namespace thead::app {
namespace {

namespace fs = std::filesystem;

struct AlignArgs {
  std::string audio, transcript, out, textgrid;
  bool noRefineSilence = false, refineSpectral = false, noRefineLearned = false;
  std::string boundaryModel;
  std::string speech = "recorded";
  int frameRate = 200;
  std::vector<std::string> classShifts;
};

/// A transcript argument: a file's text if it names a file, else the text itself.
std::string transcriptText(const std::string& arg) {
  std::error_code ec;  // a long text is no file name: no error either
  if (arg.size() < 4096 && fs::is_regular_file(arg, ec)) {
    return core::transcriptWords(core::readTextFile(arg).utf8);
  }
  return arg;
}

int runAlign(const AlignArgs& a) {
  core::AudioBuffer audio = core::decodeAudio(a.audio);
  std::string text = transcriptText(a.transcript);
  auto t0 = std::chrono::steady_clock::now();
  core::AlignOptions ao;
  ao.refineSilence = !a.noRefineSilence;
  ao.refineSpectral = a.refineSpectral;
  ao.refineLearned = !a.noRefineLearned;
  ao.boundaryModel = a.boundaryModel;
  ao.speech = *core::speechKindFromName(a.speech);  // checked by the option
  ao.framesPerSecond = a.frameRate;
  for (const auto& cs : a.classShifts) {
    auto eq = cs.find('=');
    auto ms = eq == std::string::npos ? std::nullopt : core::parseDouble(cs.substr(eq + 1));
    if (!ms) throw core::DataError("--class-shift wants CLASS=MILLISECONDS, got \"" + cs + "\"");
    ao.classShifts[cs.substr(0, eq)] = *ms / 1000.0;
  }
  core::Aligner aligner(ao);
  auto t1 = std::chrono::steady_clock::now();
  core::AlignResult r = aligner.align(audio, text);
  auto t2 = std::chrono::steady_clock::now();
  core::LabelWriteOptions w;
  core::writeLabels(r.timeline, a.out, w);
  if (!a.textgrid.empty()) {
    core::LabelWriteOptions tg;
    tg.format = core::LabelFormat::TextGridLong;
    core::writeLabels(r.timeline, a.textgrid, tg);
  }
  double secs = std::chrono::duration<double>(t2 - t1).count();
  std::printf("%s: %zu phones, %zu words aligned in %.3f s (%.3f x real time; model loaded in %.2f s)\n", a.out.c_str(),
              r.timeline.phones()->intervals.size(), r.timeline.words()->intervals.size(), secs,
              secs / audio.duration().count(), std::chrono::duration<double>(t1 - t0).count());
  if (!r.lettersToSound.empty()) {
    std::string list;
    for (const auto& wd : r.lettersToSound) list += " " + wd;
    std::printf("pronounced by letter-to-sound:%s\n", list.c_str());
  }
  return 0;
}

core::PhoneSet phoneSetArg(const std::string& s, const core::Tier& tier) {
  if (s.empty() || s == "auto") return core::guessPhoneSet(tier);
  auto p = core::phoneSetFromName(s);
  if (!p) throw core::DataError("unknown phone set \"" + s + "\" (thesis, cmu, flite, timit, auto)");
  return *p;
}

const core::Tier& phonesOf(const core::LabelTimeline& tl, const fs::path& path) {
  const core::Tier* t = tl.phones();
  if (!t) throw core::DataError("no phone tier", core::ErrorContext::inFile(path));
  return *t;
}

int runEval(const std::string& ref, const std::string& hyp, const std::string& refSet, const std::string& hypSet,
            bool perFile) {
  std::vector<std::pair<fs::path, fs::path>> pairs;
  if (fs::is_directory(ref)) {
    if (!fs::is_directory(hyp)) throw core::DataError("REF is a folder: HYP must be a folder too");
    for (const auto& e : fs::recursive_directory_iterator(ref)) {
      if (!e.is_regular_file() || (e.path().extension() != ".phn" && e.path().extension() != ".TextGrid")) continue;
      fs::path rel = fs::relative(e.path(), ref);
      for (const char* ext : {".phn", ".TextGrid"}) {
        fs::path h = fs::path(hyp) / rel;
        h.replace_extension(ext);
        if (fs::exists(h)) {
          pairs.push_back({e.path(), h});
          break;
        }
      }
    }
    if (pairs.empty()) throw core::DataError("no label files in REF have a counterpart in HYP");
  } else {
    pairs.push_back({ref, hyp});
  }
  core::AlignmentEvaluation total;
  for (const auto& [r, h] : pairs) {
    core::LabelReadOptions ro;
    if (r.extension() == ".phn" && core::detectFormat(r, core::readTextFile(r).utf8) == core::LabelFormat::TimitPhn)
      ro.format = core::LabelFormat::TimitPhn;
    core::LabelTimeline rt = core::readLabels(r, ro);
    core::LabelTimeline ht = core::readLabels(h);
    const core::Tier& rp = phonesOf(rt, r);
    const core::Tier& hp = phonesOf(ht, h);
    core::AlignmentEvaluation ev = core::evaluateAlignment(rp, phoneSetArg(refSet, rp), hp, phoneSetArg(hypSet, hp));
    if (perFile && pairs.size() > 1)
      std::printf("%s: %.1f%% within 20 ms (%zu boundaries)\n", r.string().c_str(), 100 * ev.all.within(0.020),
                  ev.all.count());
    total.add(ev);
  }
  if (pairs.size() > 1) std::printf("%zu file pairs\n", pairs.size());
  std::printf("%s", total.report().c_str());
  return 0;
}

}  // namespace

void addAlignCommands(CLI::App& app, CommandRun& run) {
  auto a = std::make_shared<AlignArgs>();
  CLI::App* al = app.add_subcommand("align", "Align audio with its transcript: phone, word and syllable times");
  al->add_option("AUDIO", a->audio, "any audio or video file FFmpeg decodes")->required();
  al->add_option("TRANSCRIPT", a->transcript, "the words said: a text file, or the text itself")->required();
  al->add_option("-o,--output", a->out, "label file to write (.phn = thesis phoneme file, .TextGrid, ...)")->required();
  al->add_option("--textgrid", a->textgrid, "also write a Praat TextGrid");
  al->add_flag("--no-refine-silence", a->noRefineSilence, "keep the decoder's speech/silence boundaries");
  al->add_option("--frame-rate", a->frameRate, "decoder frames per second: 200 (default) or 100")
      ->check(CLI::IsMember({100, 200}));
  al->add_option("--class-shift", a->classShifts, "CLASS=MS: shift boundaries before phones of a class (repeatable)")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);  // one value a use: repeat the option
  al->add_flag("--refine-spectral", a->refineSpectral, "move other boundaries to the nearest strong spectral change");
  al->add_flag("--no-refine-learned", a->noRefineLearned, "keep the boundaries the learned boundary model would move");
  al->add_option(
        "--speech", a->speech,
        "whose speech: recorded (a person's, default) or synthetic (our TTS voices): picks the built-in boundary model")
      ->check(CLI::IsMember({"recorded", "synthetic"}));
  al->add_option("--boundary-model", a->boundaryModel,
                 "boundary model written by `thead align-train` (default: built in)");
  al->callback([a, &run] { run = [a] { return runAlign(*a); }; });

  struct EvalArgs {
    std::string ref, hyp, refSet, hypSet;
    bool perFile = false;
  };
  auto e = std::make_shared<EvalArgs>();
  CLI::App* ev = app.add_subcommand("align-eval",
                                    "Score an alignment against a reference: boundaries within 10/20/25 ms, closures");
  ev->add_option("REF", e->ref, "reference labels (TIMIT .phn, TextGrid, thesis .phn), or a folder of them")
      ->required();
  ev->add_option("HYP", e->hyp, "aligned labels, or a folder with files of the same names")->required();
  ev->add_option("--ref-phones", e->refSet, "phone set of REF: timit, cmu, flite, thesis, auto (default)");
  ev->add_option("--hyp-phones", e->hypSet, "phone set of HYP (default auto)");
  ev->add_flag("--per-file", e->perFile, "also print each file's score");
  ev->callback([e, &run] { run = [e] { return runEval(e->ref, e->hyp, e->refSet, e->hypSet, e->perFile); }; });
}

}  // namespace thead::app
