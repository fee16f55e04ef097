// thead build-db SESSION -o MODEL; thead db stats|features|discard|restore|move-boundary|history|upgrade|
// undo|redo|sample MODEL ...: building the talent model and scrubbing it (thesis §2.6.4-2.6.5,
// §3.3.4-3.3.6, §4.1.1).
#include <algorithm>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "Commands.h"
#include "ConsoleProgress.h"
#include "thead/base/Error.h"
#include "thead/database/BuildModel.h"
#include "thead/database/ModelDatabase.h"
#include "thead/database/UpgradeModel.h"
#include "thead/mesh/HeadModelIo.h"
#include "thead/model/MaskContours.h"
#include "thead/player/Grain.h"
#include "thead/player/MotionExtraction.h"
#include "thead/plot/Chart.h"

namespace thead::app {
namespace {

namespace fs = std::filesystem;

struct BuildArgs {
  std::string session, out, headModel;
  core::BuildModelOptions options;
  bool acousticsOnly = false;
  bool grain = true;
  std::string resamplingName = "cubic";
};

/// Measures the grain of the model's parts on its session's recordings and writes MODEL/grain.json
/// (said as shownAs/grain.json: the folder the model is being built in is not the user's).
int runGrain(const core::Session& session, const fs::path& model, const core::GrainOptions& options,
             const fs::path& shownAs = {}) {
  const core::TalkingHead head = openTalkingHead(model);
  core::GrainReport r;
  {
    ConsoleProgress progress;
    r = core::calibrateGrain(head, session, options, progress);
  }
  for (const auto& p : r.problems) std::fprintf(stderr, "grain: %s\n", p.c_str());
  std::printf("%s\n", r.summary().c_str());
  if (r.cancelled) return 1;
  core::writeGrain(model, r);
  std::printf("grain: written to %s\n", core::grainFile(shownAs.empty() ? model : shownAs).c_str());
  return 0;
}

int runAcoustics(const core::Session& session, const std::string& model) {
  core::AcousticsReport r;
  {
    ConsoleProgress progress;
    r = core::addModelAcoustics(session, model, progress);
  }
  for (const auto& f : r.failures) printBatchFailure(f);
  if (r.cancelled) {
    std::printf("acoustics: cancelled, the model is unchanged\n");
    return 1;
  }
  std::printf("acoustics: %d sentences, %lld frames given their sound; %zu without\n", r.sentences,
              static_cast<long long>(r.frames), r.failures.size());
  return r.failures.empty() ? 0 : 1;
}

int runBuild(BuildArgs a) {
  if (a.out.empty()) throw core::DataError("say where the model goes: -o MODEL");
  core::Session session = core::Session::open(a.session);
  if (a.acousticsOnly) return runAcoustics(session, a.out);
  const fs::path headDir = a.headModel.empty() ? mesh::sessionHeadDir(session.root()) : fs::path(a.headModel);
  core::HeadModel head = mesh::readHeadModel(headDir);
  if (headDir != mesh::genericHeadModelDir()) std::printf("head: %s (%s)\n", head.name.c_str(), headDir.c_str());
  const fs::path masks = headDir / core::MaskContours::kFileName;
  core::MaskContours contours = fs::exists(masks) ? core::readMaskContours(masks) : core::defaultMaskContours(head);
  core::CameraIntrinsics cam = cameraOf(session);
  core::BuildModelReport r;
  int grainRc = 0;
  // The head and the grain go into the finished model before it replaces the one in a.out.
  auto finish = [&](const fs::path& built) {
    mesh::writeHeadModel(head, built / "head");
    if (a.grain && a.options.baseFace) grainRc = runGrain(session, built, {}, a.out);
  };
  {
    ConsoleProgress progress;
    r = core::buildModel({session, cam, head, contours, a.out, finish}, a.options, progress, printBatchFailure);
  }
  std::printf("%s\n", r.summary().c_str());
  if (r.cancelled) return 1;
  core::ModelDatabase db = core::ModelDatabase::open(a.out);
  std::printf("%s: %s", a.out.c_str(), db.statistics().text().c_str());
  return std::max(r.failed > 0 ? 1 : 0, grainRc);
}

int runStats(const std::string& model) {
  core::ModelDatabase db = core::ModelDatabase::open(model);
  std::printf("%s: %s", model.c_str(), db.statistics().text().c_str());
  auto w = db.featureWeights();
  if (!w.empty()) {
    std::printf("  feature weights (discrimination, Fig. 3.5):");
    for (const auto& f : w) std::printf(" %s %.2f", f.name.c_str(), f.weight);
    std::printf("\n");
  }
  return 0;
}

int runFeatures(const std::string& model, const std::string& feature, int bins, const std::string& plot) {
  core::ModelDatabase db = core::ModelDatabase::open(model);
  core::LabelledFeatures f = db.labelledFeatures();
  if (feature.empty()) {
    std::printf("features of %s (mean overlap of phoneme classes; weight):\n", model.c_str());
    for (const auto& w : db.featureWeights())
      std::printf("  %-16s overlap %.3f  weight %.2f\n", w.name.c_str(), w.overlap, w.weight);
    return 0;
  }
  auto it = std::find(f.names.begin(), f.names.end(), feature);
  if (it == f.names.end()) {
    std::string names;
    for (const auto& n : f.names) names += " " + n;
    throw core::DataError("no feature \"" + feature + "\"; the model has:" + names);
  }
  core::PhonemeHistogram h = core::phonemeHistogram(f, static_cast<size_t>(it - f.names.begin()), bins);
  std::fputs(h.text().c_str(), stdout);
  if (!plot.empty()) {
    core::ChartOptions o;
    o.title = "Phoneme classes along " + feature + " (Fig. 3.5)";
    o.xLabel = feature;
    o.yLabel = "share of the class";
    std::vector<core::ChartSeries> series;
    for (size_t c = 0; c < h.classes.size(); ++c) {
      core::ChartSeries s;
      s.name = std::string(core::phonemeName(h.classes[c]));
      for (int b = 0; b < h.bins; ++b)
        s.x.push_back(h.lo + (b + 0.5) * (h.hi - h.lo) / h.bins), s.y.push_back(h.counts[c][b]);
      s.color = core::paletteColor(c);
      s.markers = false;
      series.push_back(s);
    }
    core::writePng(plot, core::renderChart(o, series));
    std::printf("plot: %s\n", plot.c_str());
  }
  return 0;
}

int printEdit(const core::EditResult& r) {
  std::printf("#%lld %s (%lld frames)\n", static_cast<long long>(r.historyId), r.description.c_str(),
              static_cast<long long>(r.framesChanged));
  return 0;
}

int runHistory(const std::string& model) {
  core::ModelDatabase db = core::ModelDatabase::open(model);
  auto h = db.history();
  if (h.empty()) std::printf("no edits yet\n");
  for (const auto& e : h)
    std::printf("#%lld %s %s%s\n", static_cast<long long>(e.id), e.time.c_str(), e.description.c_str(),
                e.undone ? "  [undone]" : "");
  return 0;
}

int runSample(const std::string& model, const std::string& part, const std::string& sentence, int64_t frame,
              const std::string& out) {
  core::ModelDatabase db = core::ModelDatabase::open(model);
  for (const auto& f : db.frames(sentence)) {
    if (f.frame != frame) continue;
    auto img = db.sample(part, f.id);
    if (!img)
      throw core::DataError("frame " + std::to_string(frame) + " of " + sentence + " has no " + part + " sample");
    if (!cv::imwrite(out, *img)) throw core::IoError("cannot write the picture", core::ErrorContext::inFile(out));
    std::printf("%s: %s of %s frame %lld, %dx%d (%s, phoneme %s)\n", out.c_str(), part.c_str(), sentence.c_str(),
                static_cast<long long>(frame), img->cols, img->rows, f.discarded ? "discarded" : "kept",
                std::string(core::phonemeName(f.phoneme)).c_str());
    return 0;
  }
  throw core::DataError("the model has no frame " + std::to_string(frame) + " of sentence \"" + sentence + "\"");
}

/// Frames of a sentence in columns: the recorded head (base-face crop) above, the normalized
/// mouth below, with frame number, head turn and phoneme -- the head moves, the mouth stays put.
int runSheet(const std::string& model, const std::string& sentence, int count, const std::string& out) {
  core::ModelDatabase db = core::ModelDatabase::open(model);
  auto frames = db.frames(sentence);
  if (frames.empty()) throw core::DataError("the model has no frames of sentence \"" + sentence + "\"");
  const bool hasBase =
      std::any_of(db.parts().begin(), db.parts().end(), [](const core::ModelPart& p) { return p.name == "base"; });
  const int colW = 160;
  const core::ModelPart& mouth = db.part("mouth");
  const int mouthH = colW * mouth.view.height / mouth.view.width;
  int baseH = 0;
  if (hasBase) baseH = colW * db.part("base").view.height / db.part("base").view.width;
  const int labelH = 16;
  count = std::min<int>(count, static_cast<int>(frames.size()));
  cv::Mat sheet(baseH + mouthH + labelH, count * colW, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int c = 0; c < count; ++c) {
    const core::ModelFrame& f = frames[static_cast<size_t>(c) * (frames.size() - 1) / std::max(1, count - 1)];
    cv::Mat tile;
    if (hasBase) {
      cv::resize(*db.sample("base", f.id), tile, cv::Size(colW, baseH), 0, 0, cv::INTER_AREA);
      tile.copyTo(sheet(cv::Rect(c * colW, 0, colW, baseH)));
    }
    cv::resize(*db.sample("mouth", f.id), tile, cv::Size(colW, mouthH), 0, 0, cv::INTER_LINEAR);
    tile.copyTo(sheet(cv::Rect(c * colW, baseH, colW, mouthH)));
    char label[96];
    std::snprintf(label, sizeof label, "#%lld ry %+.1f %s", static_cast<long long>(f.frame), f.pose.rotationDeg.y,
                  std::string(core::phonemeName(f.phoneme)).c_str());
    cv::putText(sheet, label, {c * colW + 3, baseH + mouthH + 12}, cv::FONT_HERSHEY_PLAIN, 0.9, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
  }
  if (!cv::imwrite(out, sheet)) throw core::IoError("cannot write the picture", core::ErrorContext::inFile(out));
  std::printf("%s: %d frames of %s, recorded head above, normalized mouth below\n", out.c_str(), count,
              sentence.c_str());
  return 0;
}

/// The viseme distance matrix for the phonemes seen at segment centres.
int runMotions(const std::string& model, std::string out) {
  core::ModelDatabase db = core::ModelDatabase::open(model);
  core::MotionExtractionReport rep;
  core::MotionLibrary lib;
  {
    ConsoleProgress progress;
    lib = core::extractMotionLibrary(db, core::MotionExtractionOptions{}, progress, &rep);
  }
  if (out.empty()) out = (fs::path(model) / "motions.json").string();
  if (lib.motions.empty())
    throw core::DataError(
        "no head motion around any accent: the recordings' heads hardly move (synthesis keeps the built-in library)");
  lib.write(out);
  std::printf("%s\n%zu motions -> %s\n", rep.summary().c_str(), lib.motions.size(), out.c_str());
  return 0;
}

int runVisemes(const std::string& model) {
  core::ModelDatabase db = core::ModelDatabase::open(model);
  core::VisemeDistanceMatrix m = db.visemeDistanceMatrix();
  std::vector<core::Phoneme> seen;
  for (int p = 0; p < core::kPhonemeCount; ++p)
    if (m.samples[p] > 0) seen.push_back(static_cast<core::Phoneme>(p));
  std::printf("viseme distances (0..1) of the %zu phonemes seen at segment centres (count in brackets):\n     ",
              seen.size());
  for (auto b : seen) std::printf("%4s", std::string(core::phonemeName(b)).c_str());
  std::printf("\n");
  for (auto a : seen) {
    std::printf("%-4s", std::string(core::phonemeName(a)).c_str());
    std::printf(" ");
    for (auto b : seen) std::printf("%4.0f", 100 * m(a, b));
    std::printf("  (%d)\n", m.samples[core::index(a)]);
  }
  std::printf("(in hundredths)\n");
  return 0;
}

}  // namespace

void addDatabaseCommands(CLI::App& app, CommandRun& run) {
  auto b = std::make_shared<BuildArgs>();
  CLI::App* bd = app.add_subcommand(
      "build-db", "Build the talent model (normalized samples, features, catalog) from an analysed, labelled session");
  bd->add_option("SESSION", b->session, "session folder (analysed and labelled)")->required();
  bd->add_option("-o,--output", b->out,
                 "model folder to write (built in MODEL.building beside it and put in place when finished: a failed "
                 "build leaves the model that was; run again, it goes on)")
      ->required();
  bd->add_option("--jobs", b->options.jobs, "parallel sentences (default: one per core)")->check(CLI::Range(0, 256));
  bd->add_flag("--redo", b->options.redo, "extract again sentences an interrupted build had done");
  bd->add_option("--crf", b->options.codec.crf,
                 "codec quality of the mouth samples (default 27; lower = better, larger)")
      ->check(CLI::Range(0, 51));
  bd->add_option("--key-interval", b->options.codec.keyInterval,
                 "a key sample at least every N (default 0: from the sample size, 15 to 30)")
      ->check(CLI::Range(0, 1000));
  bd->add_option("--eye-crf", b->options.eyeCodec.crf, "codec quality of the eye samples (default 22)")
      ->check(CLI::Range(0, 51));
  bd->add_option("--base-crf", b->options.baseCodec.crf,
                 "codec quality of the base-face crops of the 2.5D renderer (default 28)")
      ->check(CLI::Range(0, 51));
  bd->add_option("--base-margin", b->options.baseMargin,
                 "base-face crops: the head's width and height above its centre times this (default 2: the hair, "
                 "ears and shoulders the base frame's, not the backdrop's)")
      ->check(CLI::Range(1.0, 4.0));
  bd->add_option("--preset", b->options.codec.preset, "x264/x265 preset of the mouth samples (default slow)");
  auto codecName = std::make_shared<std::string>("hevc");
  bd->add_option("--codec", *codecName, "sample codec: hevc (default) or h264")->check(CLI::IsMember({"hevc", "h264"}));
  bd->add_flag("!--chroma420", b->options.codec.chroma444, "halve the colour resolution (4:2:0; default 4:4:4)");
  bd->add_option("--resolution-scale", b->options.resolutionScale,
                 "normalized samples at this times the resolution that keeps the parts' pixel count (default 1)")
      ->check(CLI::Range(0.25, 4.0));
  bd->add_option("--resampling", b->resamplingName,
                 "how the normalized samples are resampled from the frames: cubic (default), lanczos or linear "
                 "(softer)")
      ->check(CLI::IsMember({"linear", "cubic", "lanczos"}));
  bd->add_option("--viseme-level", b->options.visemeLevel, "viseme level of the lookup table (0..4, default 3)")
      ->check(CLI::Range(0, 4));
  bd->add_option("--head,--head-model", b->headModel,
                 "the talent's head model folder, the surfaces the parts are normalized on and the model's head "
                 "(default: SESSION/head if there, e.g. from thead scan fit, else the generic head)");
  bd->add_flag("!--no-base-face", b->options.baseFace, "do not store base-face crops");
  bd->add_option("--base-minutes", b->options.baseMinutes,
                 "base-face crops for at most this many minutes of the recordings, in sentences spread evenly over "
                 "the session; the players draw base frames from them (default 30; 0: every sentence's)")
      ->check(CLI::Range(0.0, 100000.0));
  bd->add_option("--sentence", b->options.only, "only this sentence (repeatable)");
  bd->add_flag(
      "!--no-grain", b->grain,
      "do not measure the grain the 2.5D renderer adds back to the samples (MODEL/grain.json; see `thead db grain`)");
  bd->add_flag(
      "--acoustics-only", b->acousticsOnly,
      "only store the sound of each frame of the existing model MODEL (for the acoustic target of unit selection; "
      "models built before build-db stored it)");
  bd->callback([b, codecName, &run] {
    b->options.codec.kind = b->options.eyeCodec.kind = core::parseSampleCodec(*codecName);
    b->options.resampling = *core::parseResampling(b->resamplingName);
    if (b->options.codec.keyInterval > 0) b->options.eyeCodec.keyInterval = b->options.codec.keyInterval;
    b->options.eyeCodec.chroma444 = b->options.codec.chroma444;
    run = [b] { return runBuild(*b); };
  });

  CLI::App* db = app.add_subcommand("db", "Inspect and scrub a talent model");
  db->require_subcommand(1);
  auto model = std::make_shared<std::string>();
  auto st = db->add_subcommand("stats", "Sizes, samples, compression, PCA, lookup table");
  st->add_option("MODEL", *model, "model folder")->required();
  st->callback([model, &run] { run = [model] { return runStats(*model); }; });

  auto fa = std::make_shared<std::tuple<std::string, std::string, int, std::string>>("", "", 24, "");
  auto fe = db->add_subcommand("features", "Feature weights, or the histogram of one feature per phoneme (Fig. 3.5)");
  fe->add_option("MODEL", std::get<0>(*fa), "model folder")->required();
  fe->add_option("FEATURE", std::get<1>(*fa), "a feature (mouth_width_mm, upper_lip_mm, lower_lip_mm, pca_1, ...)");
  fe->add_option("--bins", std::get<2>(*fa), "histogram bins (default 24)")->check(CLI::Range(4, 200));
  fe->add_option("--plot", std::get<3>(*fa), "also draw the histograms (PNG)");
  fe->callback([fa, &run] {
    run = [fa] { return runFeatures(std::get<0>(*fa), std::get<1>(*fa), std::get<2>(*fa), std::get<3>(*fa)); };
  });

  struct RangeArgs {
    std::string model, sentence, frames, reason;
  };
  auto ra = std::make_shared<RangeArgs>();
  auto di = db->add_subcommand("discard", "Leave frames out of synthesis (laughs, head turned too far), with a reason");
  di->add_option("MODEL", ra->model, "model folder")->required();
  di->add_option("--sentence", ra->sentence, "sentence id")->required();
  di->add_option("--frames", ra->frames, "frame range A-B (or one frame)")->required();
  di->add_option("--reason", ra->reason, "why")->required();
  di->callback([ra, &run] {
    run = [ra] {
      core::ModelDatabase m = core::ModelDatabase::open(ra->model);
      return printEdit(m.discard(ra->sentence, core::FrameRange::parse(ra->frames), ra->reason));
    };
  });
  auto re = db->add_subcommand("restore", "Take discarded frames back");
  re->add_option("MODEL", ra->model, "model folder")->required();
  re->add_option("--sentence", ra->sentence, "sentence id")->required();
  re->add_option("--frames", ra->frames, "frame range A-B (or one frame)")->required();
  re->callback([ra, &run] {
    run = [ra] {
      core::ModelDatabase m = core::ModelDatabase::open(ra->model);
      return printEdit(m.restore(ra->sentence, core::FrameRange::parse(ra->frames)));
    };
  });
  auto mb = std::make_shared<std::tuple<std::string, std::string, int, double>>("", "", 0, 0.0);
  auto mv = db->add_subcommand("move-boundary",
                               "Move the boundary after phoneme segment INDEX of a sentence (closure correction)");
  mv->add_option("MODEL", std::get<0>(*mb), "model folder")->required();
  mv->add_option("--sentence", std::get<1>(*mb), "sentence id")->required();
  mv->add_option("--index", std::get<2>(*mb), "segment index (0-based); the boundary between it and the next moves")
      ->required();
  mv->add_option("--time", std::get<3>(*mb), "new boundary time, seconds")->required();
  mv->callback([mb, &run] {
    run = [mb] {
      core::ModelDatabase m = core::ModelDatabase::open(std::get<0>(*mb));
      return printEdit(m.moveBoundary(std::get<1>(*mb), std::get<2>(*mb), core::Seconds(std::get<3>(*mb))));
    };
  });
  struct GrainArgs {
    std::string model, session;
    core::GrainOptions options;
    bool off = false;
  };
  auto ga = std::make_shared<GrainArgs>();
  auto gr = db->add_subcommand("grain",
                               "Measure the grain the 2.5D renderer adds back to the samples (their resampling and "
                               "compression smooth the skin): recorded frames re-rendered with their own samples");
  gr->add_option("MODEL", ga->model, "model folder")->required();
  gr->add_option("--session", ga->session, "the session the model was built from (its recordings)");
  gr->add_option("--frames", ga->options.frames, "recorded frames re-rendered (default 72)")
      ->check(CLI::Range(1, 100000));
  gr->add_option("--max-sd", ga->options.maxSd, "the most noise given a part, grey levels (default 6)")
      ->check(CLI::Range(0.0, 64.0));
  gr->add_option("--part", ga->options.parts,
                 "a part to grain, or base (the base-face crops); repeatable; default mouth and base (docs/player.md)");
  gr->add_flag("--off", ga->off, "remove the model's grain file: render without grain");
  gr->callback([ga, &run] {
    run = [ga] {
      if (ga->off) {
        core::ModelDatabase::open(ga->model);  // a model folder, not any folder
        fs::remove(core::grainFile(ga->model));
        std::printf("grain: off (%s removed); the model renders without grain\n", core::grainFile(ga->model).c_str());
        return 0;
      }
      if (ga->session.empty()) throw core::DataError("say which recordings to measure on: --session SESSION");
      return runGrain(core::Session::open(ga->session), ga->model, ga->options);
    };
  });
  addMasksCommand(db, run);
  auto hi = db->add_subcommand("history", "The edits, oldest first");
  hi->add_option("MODEL", *model, "model folder")->required();
  hi->callback([model, &run] { run = [model] { return runHistory(*model); }; });
  auto ck =
      db->add_subcommand("check", "Check the catalog: SQLite's integrity and foreign-key checks (exit 1 on a problem)");
  ck->add_option("MODEL", *model, "model folder")->required();
  ck->callback([model, &run] {
    run = [model] {
      const std::vector<std::string> problems = core::ModelDatabase::checkCatalog(*model);
      for (const auto& p : problems) std::printf("problem: %s\n", p.c_str());
      const fs::path cat = fs::path(*model) / core::ModelDatabase::kCatalogName;
      if (!problems.empty()) {
        std::printf("%s: damaged (%zu problems): rebuild the model with thead build-db\n", cat.c_str(),
                    problems.size());
        return 1;
      }
      std::printf("%s: sound (%zu history entries)\n", cat.c_str(), core::ModelDatabase::open(*model).history().size());
      return 0;
    };
  });
  auto up = db->add_subcommand("upgrade",
                               "Rewrite a model of an older format in this program's (its catalog converted in one "
                               "transaction; the sample archives are kept)");
  up->add_option("MODEL", *model, "model folder")->required();
  auto noCompact = std::make_shared<bool>(false);
  up->add_flag("--no-compact", *noCompact,
               "do not rewrite the catalog file after the conversion (it keeps the space the old rows held)");
  up->callback([model, noCompact, &run] {
    run = [model, noCompact] {
      core::UpgradeModelOptions o;
      o.compact = !*noCompact;
      ConsoleProgress progress;
      const core::UpgradeModelResult r = core::upgradeModel(*model, o, progress);
      if (!r.upgraded) {
        std::printf("%s: already of version %d\n", model->c_str(), r.toVersion);
        return 0;
      }
      std::printf(
          "%s: upgraded from version %d to %d: %lld frames, %lld samples in %lld blocks, %lld frames' cepstra; "
          "catalog %.1f MB -> %.1f MB\n",
          model->c_str(), r.fromVersion, r.toVersion, static_cast<long long>(r.frames),
          static_cast<long long>(r.samples), static_cast<long long>(r.blocks), static_cast<long long>(r.acousticFrames),
          r.catalogBytesBefore / 1e6, r.catalogBytesAfter / 1e6);
      return 0;
    };
  });
  for (bool isUndo : {true, false}) {
    auto c = db->add_subcommand(isUndo ? "undo" : "redo", isUndo ? "Undo the last edit" : "Redo the last undone edit");
    c->add_option("MODEL", *model, "model folder")->required();
    c->callback([model, isUndo, &run] {
      run = [model, isUndo] {
        core::ModelDatabase m = core::ModelDatabase::open(*model);
        auto r = isUndo ? m.undo() : m.redo();
        if (r) return printEdit(*r);
        std::printf("nothing to %s\n", isUndo ? "undo" : "redo");
        return 0;
      };
    });
  }
  auto sh = std::make_shared<std::tuple<std::string, std::string, int, std::string>>("", "", 8, "");
  auto se =
      db->add_subcommand("sheet", "Frames of a sentence: the recorded head above, the normalized mouth below (PNG)");
  se->add_option("MODEL", std::get<0>(*sh), "model folder")->required();
  se->add_option("--sentence", std::get<1>(*sh), "sentence id")->required();
  se->add_option("--frames", std::get<2>(*sh), "columns (default 8)")->check(CLI::Range(1, 64));
  se->add_option("-o,--output", std::get<3>(*sh), "picture file (PNG)")->required();
  se->callback([sh, &run] {
    run = [sh] { return runSheet(std::get<0>(*sh), std::get<1>(*sh), std::get<2>(*sh), std::get<3>(*sh)); };
  });
  auto vi = db->add_subcommand("visemes", "The talent's viseme distance matrix (Eq. 3-2)");
  vi->add_option("MODEL", *model, "model folder")->required();
  vi->callback([model, &run] { run = [model] { return runVisemes(*model); }; });
  auto mo = std::make_shared<std::pair<std::string, std::string>>();
  auto mc = db->add_subcommand(
      "motions",
      "The talent's head motions around pitch accents (§3.4.2-3.4.3): MODEL/motions.json, which thead synth then uses");
  mc->add_option("MODEL", mo->first, "model folder")->required();
  mc->add_option("-o,--output", mo->second, "library file (default MODEL/motions.json)");
  mc->callback([mo, &run] { run = [mo] { return runMotions(mo->first, mo->second); }; });
  auto sa =
      std::make_shared<std::tuple<std::string, std::string, std::string, int64_t, std::string>>("", "mouth", "", 0, "");
  auto sm = db->add_subcommand("sample", "Write one stored sample as a picture");
  sm->add_option("MODEL", std::get<0>(*sa), "model folder")->required();
  sm->add_option("--part", std::get<1>(*sa), "part (mouth, eye-left, eye-right, base; default mouth)");
  sm->add_option("--sentence", std::get<2>(*sa), "sentence id")->required();
  sm->add_option("--frame", std::get<3>(*sa), "frame number")->required();
  sm->add_option("-o,--output", std::get<4>(*sa), "picture file (PNG)")->required();
  sm->callback([sa, &run] {
    run = [sa] {
      return runSample(std::get<0>(*sa), std::get<1>(*sa), std::get<2>(*sa), std::get<3>(*sa), std::get<4>(*sa));
    };
  });
}

}  // namespace thead::app
