// thead pose-study: the pose precision study of thesis Fig. 2.24 (POSIT against OpenCV's
// solvePnP on the same perturbed feature points).
#include <cstdio>

#include "Commands.h"
#include "thead/analysis/PoseStudy.h"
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

}  // namespace

void addAnalysisCommands(CLI::App& app, CommandRun& run) {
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
