// thead build-db SESSION -o MODEL; thead db stats|features|discard|restore|move-boundary|history|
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
#include "thead/mesh/HeadModelIo.h"
#include "thead/model/MaskContours.h"
#include "thead/plot/Chart.h"

namespace thead::app {
namespace {

namespace fs = std::filesystem;

struct BuildArgs {
  std::string session, out, headModel;
  core::BuildModelOptions options;
};

int runBuild(BuildArgs a) {
  if (a.out.empty()) throw core::DataError("say where the model goes: -o MODEL");
  core::Session session = core::Session::open(a.session);
  const fs::path headDir = a.headModel.empty() ? mesh::genericHeadModelDir() : fs::path(a.headModel);
  core::HeadModel head = mesh::readHeadModel(headDir);
  const fs::path masks = headDir / core::MaskContours::kFileName;
  core::MaskContours contours = fs::exists(masks) ? core::readMaskContours(masks) : core::defaultMaskContours(head);
  core::CameraIntrinsics cam = sessionCamera(session);
  core::BuildModelReport r;
  {
    ConsoleProgress progress;
    r = core::buildModel(session, cam, head, contours, a.out, a.options, progress, printBatchFailure);
  }
  std::printf("%s\n", r.summary().c_str());
  if (r.cancelled) return 1;
  mesh::writeHeadModel(head, fs::path(a.out) / "head");
  core::ModelDatabase db = core::ModelDatabase::open(a.out);
  std::printf("%s: %s", a.out.c_str(), db.statistics().text().c_str());
  return r.failed > 0 ? 1 : 0;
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
    for (const auto& w : db.featureWeights()) std::printf("  %-16s overlap %.3f  weight %.2f\n", w.name.c_str(), w.overlap, w.weight);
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
      for (int b = 0; b < h.bins; ++b) s.x.push_back(h.lo + (b + 0.5) * (h.hi - h.lo) / h.bins), s.y.push_back(h.counts[c][b]);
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
  std::printf("#%lld %s (%lld frames)\n", static_cast<long long>(r.historyId), r.description.c_str(), static_cast<long long>(r.framesChanged));
  return 0;
}

int runHistory(const std::string& model) {
  core::ModelDatabase db = core::ModelDatabase::open(model);
  auto h = db.history();
  if (h.empty()) std::printf("no edits yet\n");
  for (const auto& e : h) std::printf("#%lld %s %s%s\n", static_cast<long long>(e.id), e.time.c_str(), e.description.c_str(), e.undone ? "  [undone]" : "");
  return 0;
}

int runSample(const std::string& model, const std::string& part, const std::string& sentence, int64_t frame, const std::string& out) {
  core::ModelDatabase db = core::ModelDatabase::open(model);
  for (const auto& f : db.frames(sentence)) {
    if (f.frame != frame) continue;
    auto img = db.sample(part, f.id);
    if (!img) throw core::DataError("frame " + std::to_string(frame) + " of " + sentence + " has no " + part + " sample");
    if (!cv::imwrite(out, *img)) throw core::IoError("cannot write the picture", core::ErrorContext::inFile(out));
    std::printf("%s: %s of %s frame %lld, %dx%d (%s, phoneme %s)\n", out.c_str(), part.c_str(), sentence.c_str(),
                static_cast<long long>(frame), img->cols, img->rows, f.discarded ? "discarded" : "kept",
                std::string(core::phonemeName(f.phoneme)).c_str());
    return 0;
  }
  throw core::DataError("the model has no frame " + std::to_string(frame) + " of sentence \"" + sentence + "\"");
}

}  // namespace

void addDatabaseCommands(CLI::App& app, CommandRun& run) {
  auto b = std::make_shared<BuildArgs>();
  CLI::App* bd = app.add_subcommand("build-db", "Build the talent model (normalized samples, features, catalog) from an analysed, labelled session");
  bd->add_option("SESSION", b->session, "session folder (analysed and labelled)")->required();
  bd->add_option("-o,--output", b->out, "model folder to write")->required();
  bd->add_option("--jobs", b->options.jobs, "parallel sentences (default: one per core)")->check(CLI::Range(0, 256));
  bd->add_flag("--redo", b->options.redo, "extract again sentences an interrupted build had done");
  bd->add_option("--crf", b->options.codec.crf, "x264 quality of the samples (default 21; lower = better, larger)")->check(CLI::Range(0, 51));
  bd->add_option("--key-interval", b->options.codec.keyInterval, "a key sample at least every N (default 15)")->check(CLI::Range(1, 1000));
  bd->add_option("--preset", b->options.codec.preset, "x264 preset (default medium)");
  bd->add_flag("--chroma444", b->options.codec.chroma444, "keep full colour resolution (4:4:4)");
  bd->add_option("--viseme-level", b->options.visemeLevel, "viseme level of the lookup table (0..4, default 3)")->check(CLI::Range(0, 4));
  bd->add_option("--head-model", b->headModel, "head model folder (default: the generic model)");
  bd->add_flag("!--no-base-face", b->options.baseFace, "do not store base-face crops");
  bd->add_option("--sentence", b->options.only, "only this sentence (repeatable)");
  bd->callback([b, &run] { run = [b] { return runBuild(*b); }; });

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
  fe->callback([fa, &run] { run = [fa] { return runFeatures(std::get<0>(*fa), std::get<1>(*fa), std::get<2>(*fa), std::get<3>(*fa)); }; });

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
  auto mv = db->add_subcommand("move-boundary", "Move the boundary after phoneme segment INDEX of a sentence (closure correction)");
  mv->add_option("MODEL", std::get<0>(*mb), "model folder")->required();
  mv->add_option("--sentence", std::get<1>(*mb), "sentence id")->required();
  mv->add_option("--index", std::get<2>(*mb), "segment index (0-based); the boundary between it and the next moves")->required();
  mv->add_option("--time", std::get<3>(*mb), "new boundary time, seconds")->required();
  mv->callback([mb, &run] {
    run = [mb] {
      core::ModelDatabase m = core::ModelDatabase::open(std::get<0>(*mb));
      return printEdit(m.moveBoundary(std::get<1>(*mb), std::get<2>(*mb), core::Seconds(std::get<3>(*mb))));
    };
  });
  auto hi = db->add_subcommand("history", "The edits, oldest first");
  hi->add_option("MODEL", *model, "model folder")->required();
  hi->callback([model, &run] { run = [model] { return runHistory(*model); }; });
  auto un = db->add_subcommand("undo", "Undo the last edit");
  un->add_option("MODEL", *model, "model folder")->required();
  un->callback([model, &run] {
    run = [model] {
      core::ModelDatabase m = core::ModelDatabase::open(*model);
      auto r = m.undo();
      if (!r) {
        std::printf("nothing to undo\n");
        return 0;
      }
      return printEdit(*r);
    };
  });
  auto rd = db->add_subcommand("redo", "Redo the last undone edit");
  rd->add_option("MODEL", *model, "model folder")->required();
  rd->callback([model, &run] {
    run = [model] {
      core::ModelDatabase m = core::ModelDatabase::open(*model);
      auto r = m.redo();
      if (!r) {
        std::printf("nothing to redo\n");
        return 0;
      }
      return printEdit(*r);
    };
  });
  auto sa = std::make_shared<std::tuple<std::string, std::string, std::string, int64_t, std::string>>("", "mouth", "", 0, "");
  auto sm = db->add_subcommand("sample", "Write one stored sample as a picture");
  sm->add_option("MODEL", std::get<0>(*sa), "model folder")->required();
  sm->add_option("--part", std::get<1>(*sa), "part (mouth, eye-left, eye-right, base; default mouth)");
  sm->add_option("--sentence", std::get<2>(*sa), "sentence id")->required();
  sm->add_option("--frame", std::get<3>(*sa), "frame number")->required();
  sm->add_option("-o,--output", std::get<4>(*sa), "picture file (PNG)")->required();
  sm->callback([sa, &run] { run = [sa] { return runSample(std::get<0>(*sa), std::get<1>(*sa), std::get<2>(*sa), std::get<3>(*sa), std::get<4>(*sa)); }; });
}

}  // namespace thead::app
