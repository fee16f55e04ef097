// thead pose-study: the pose precision study of thesis Fig. 2.24 (POSIT against OpenCV's
// solvePnP on the same perturbed feature points).
#include <cstdio>

#include "Commands.h"
#include <mutex>

#include "ConsoleProgress.h"
#include "thead/analysis/PoseStudy.h"
#include "thead/analysis/SessionAnalysis.h"
#include "thead/media/VideoReader.h"
#include "thead/talent/RecordTalent.h"
#include "thead/talent/TalentTraining.h"
#include "thead/base/Error.h"
#include "thead/mesh/HeadModelIo.h"

namespace thead::app {
namespace {

struct StudyArgs {
  std::vector<double> perturbations{0.5, 1.0, 1.5, 2.0};
  int samples = 20000;
  std::string plot;
  bool noOpenCv = false;
};

int runStudy(const StudyArgs& a) {
  core::HeadModel m = mesh::readHeadModel(mesh::genericHeadModelDir());
  std::vector<glm::dvec3> pts;
  for (const char* n : {core::landmarks::kEyeLeftOuter, core::landmarks::kEyeLeftInner, core::landmarks::kEyeRightInner,
                        core::landmarks::kEyeRightOuter, core::landmarks::kNostrilLeft, core::landmarks::kNostrilRight})
    pts.push_back(m.landmarkPosition(n));
  core::PoseStudyOptions o;
  o.perturbationsPx = a.perturbations;
  o.samples = a.samples;
  o.withOpenCv = !a.noOpenCv;
  core::PoseStudy s = core::runPoseStudy(pts, o);
  std::printf("Pose from the 4 eye corners and 2 nostrils of the generic model, head 800 mm away (640x480, f = %.0f px),\n"
              "true pose rx 5, ry 5 degrees; each point moved by one of 9 offsets (dx, dy in {-p, 0, p}), %s.\n\n"
              "The points as modelled (nostrils 20 mm in front of the eye corners):\n%s",
              o.camera.fx, a.samples == 0 ? "all 9^6 combinations" : (std::to_string(a.samples) + " combinations drawn").c_str(),
              s.table().c_str());
  o.coplanar = true;
  core::PoseStudy flat = core::runPoseStudy(pts, o);
  std::printf("\nThe points flattened onto their plane (the thesis's coplanar case):\n%s", flat.table().c_str());
  if (!a.plot.empty()) {
    core::writePoseStudyPlot(s, a.plot);
    std::printf("\nplot: %s\n", a.plot.c_str());
  }
  return 0;
}

struct AnalyzeArgs {
  std::string session, training;
  int jobs = 0;
  bool redo = false;
};

int runAnalyze(const AnalyzeArgs& a) {
  core::Session session = core::Session::open(a.session);
  std::filesystem::path training = a.training.empty() ? session.root() / "analysis-training.json" : std::filesystem::path(a.training);
  if (!std::filesystem::exists(training))
    throw core::IoError("no training file: mark a few frames and colour samples (or, for a virtual-talent session, run "
                        "thead analyze-train SESSION --from-truth)",
                        core::ErrorContext::inFile(training));
  core::HeadModel m = mesh::readHeadModel(mesh::genericHeadModelDir());
  std::vector<glm::dvec3> pose;
  for (const auto& n : core::poseFeatures()) pose.push_back(m.landmarkPosition(n));
  core::AnalysisTraining tr = core::AnalysisTraining::read(training);
  tr.sampleRegions(session);
  core::FaceModel model = core::FaceModel::train(tr, pose);
  core::CameraIntrinsics cam;
  if (!session.calibration().empty() && std::filesystem::exists(session.resolve(session.calibration()))) {
    cam = core::readCalibration(session.resolve(session.calibration()));
  } else {
    if (session.sentences().empty()) throw core::DataError("the session has no sentences");
    auto r = core::VideoReader::open(session.resolve(session.sentences().front().video));
    cam = core::CameraIntrinsics::talentDefault(r->info().width, r->info().height);
    std::printf("no camera calibration: assuming a 26-degree field of view\n");
  }
  core::BatchOptions bo;
  bo.jobs = a.jobs;
  bo.redoDone = a.redo;
  std::mutex printing;
  core::SessionAnalysisReport r;
  {
    ConsoleProgress progress;
    r = core::analyzeSession(session, model, cam, bo, progress, [&](const core::BatchFailure& f) {
      std::lock_guard<std::mutex> lock(printing);
      std::fprintf(stderr, "\r\033[Kfailed: %s: %s\n", f.id.c_str(), f.message.c_str());
    });
  }
  std::printf("%s\n", r.batch.summary().c_str());
  if (r.frames)
    std::printf("%lld frames, face found in %lld (%.1f%%); %.2f ms a frame analysing (decoding excluded)\n",
                static_cast<long long>(r.frames), static_cast<long long>(r.found), 100.0 * r.found / r.frames,
                1000 * r.secondsAnalysing / r.frames);
  return r.batch.failed > 0 ? 1 : 0;
}

int runTrain(const std::string& sessionDir, const std::string& out, int frames) {
  core::Session session = core::Session::open(sessionDir);
  core::AnalysisTraining t = core::trainingFromTruth(session, frames);
  std::filesystem::path path = out.empty() ? session.root() / "analysis-training.json" : std::filesystem::path(out);
  t.write(path);
  std::printf("%s: %zu marked frames, %zu skin, %zu lip, %zu hair colour samples (from the ground truth)\n", path.c_str(),
              t.frames.size(), t.skin.size(), t.lips.size(), t.hair.size());
  return 0;
}

}  // namespace

void addAnalysisCommands(CLI::App& app, CommandRun& run) {
  auto aa = std::make_shared<AnalyzeArgs>();
  CLI::App* an = app.add_subcommand("analyze", "Locate the face and measure its features in every frame of a session (analysis/ID.csv)");
  an->add_option("SESSION", aa->session, "session folder")->required();
  an->add_option("--training", aa->training, "training file (default: SESSION/analysis-training.json)");
  an->add_option("--jobs", aa->jobs, "parallel sentences (default: one per core)")->check(CLI::Range(0, 256));
  an->add_flag("--redo", aa->redo, "analyse sentences done before again");
  an->callback([aa, &run] { run = [aa] { return runAnalyze(*aa); }; });
  auto ta = std::make_shared<std::tuple<std::string, std::string, int>>("", "", 4);
  CLI::App* tr = app.add_subcommand("analyze-train", "Write an analysis training file from a virtual-talent session's ground truth");
  tr->add_option("SESSION", std::get<0>(*ta), "virtual-talent session folder")->required();
  tr->add_option("-o,--output", std::get<1>(*ta), "training file (default: SESSION/analysis-training.json)");
  tr->add_option("--frames", std::get<2>(*ta), "frames to mark (default 4)")->check(CLI::Range(1, 100));
  tr->callback([ta, &run] { run = [ta] { return runTrain(std::get<0>(*ta), std::get<1>(*ta), std::get<2>(*ta)); }; });

  auto a = std::make_shared<StudyArgs>();
  CLI::App* p = app.add_subcommand("pose-study", "Pose error against feature-point error (Fig. 2.24): POSIT and solvePnP");
  p->add_option("--perturbation", a->perturbations, "feature point errors in pixels (repeatable; default 0.5 1 1.5 2)")
      ->expected(1)->allow_extra_args(false)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  p->add_option("--samples", a->samples, "combinations per perturbation (0: all 9^6 = 531441; default 20000)")->check(CLI::Range(0, 10000000));
  p->add_option("--plot", a->plot, "also draw the mean angle error against the perturbation (PNG)");
  p->add_flag("--no-opencv", a->noOpenCv, "POSIT only");
  p->callback([a, &run] { run = [a] { return runStudy(*a); }; });
}

}  // namespace thead::app
