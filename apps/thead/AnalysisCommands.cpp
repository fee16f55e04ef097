// thead pose-study: the pose precision study of thesis Fig. 2.24 (POSIT against OpenCV's
// solvePnP on the same perturbed feature points).
#include <cmath>
#include <cstdio>
#include <mutex>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "Commands.h"
#include "ConsoleProgress.h"
#include "thead/analysis/PoseStudy.h"
#include "thead/analysis/SessionAnalysis.h"
#include "thead/analysis/ShapeFilter.h"
#include "thead/analysis/TrainingCheck.h"
#include "thead/base/Error.h"
#include "thead/media/VideoReader.h"
#include "thead/mesh/HeadModelIo.h"
#include "thead/talent/RecordTalent.h"
#include "thead/talent/TalentTraining.h"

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
  const std::vector<glm::dvec3> pts = m.landmarkPositions(core::poseFeatures());
  core::PoseStudyOptions o;
  o.perturbationsPx = a.perturbations;
  o.samples = a.samples;
  o.withOpenCv = !a.noOpenCv;
  core::PoseStudy s = core::runPoseStudy(pts, o);
  std::printf(
      "Pose from the 4 eye corners and 2 nostrils of the generic model, head 800 mm away (640x480, f = %.0f px),\n"
      "true pose rx 5, ry 5 degrees; each point moved by one of 9 offsets (dx, dy in {-p, 0, p}), %s.\n\n"
      "The points as modelled (nostrils 20 mm in front of the eye corners):\n%s",
      o.camera.fx,
      a.samples == 0 ? "all 9^6 combinations" : (std::to_string(a.samples) + " combinations drawn").c_str(),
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
  std::string session, training, overlay, out, video, head;
  int jobs = 0;
  bool redo = false;
  bool train = false;
};

/// What the analysis learns from the training file: the colour boxes, the person's layout and
/// head model, the kernels and the shape filter's five parameters (Fig. 2.18-2.19 as PNG into
/// plotsDir when given).
int printTraining(const core::FaceModel& m, const core::AnalysisTraining& t, const std::string& plotsDir) {
  auto boxes = [](const core::ColourClass& c) {
    std::string out;
    for (const auto& b : c.boxes) {
      char buf[160];
      std::snprintf(buf, sizeof buf, " [hue %.0f..%.0f deg, sat %.2f..%.2f, lum %.2f..%.2f]", b.hueLo, b.hueHi, b.satLo,
                    b.satHi, b.lumLo, b.lumHi);
      out += buf;
    }
    return out.empty() ? std::string(" (none)") : out;
  };
  std::printf("colour boxes (Eq. 2-4): skin%s\n                         lips%s\n                         hair%s\n",
              boxes(m.skin).c_str(), boxes(m.lips).c_str(), boxes(m.hair).c_str());
  std::printf(
      "head model: inner eye corners %.1f px apart, %zu features in the layout, 3D pose points %s, %zu kernels\n",
      m.innerEyeDistancePx, m.layout.size(), m.personalized ? "fitted to the marked frames" : "generic",
      m.kernels.size());
  std::printf("inner lip edges: %+.2f px each against the measure (from the marked open mouths; 0 without one)\n",
              m.lipEdgeOffsetPx);
  if (!std::isnan(m.skinReferenceBgr.x))
    std::printf("skin reference (white balance): B %.0f G %.0f R %.0f\n", m.skinReferenceBgr.x, m.skinReferenceBgr.y,
                m.skinReferenceBgr.z);
  const auto& sp = m.shapeScan.best;
  if (m.shapeScan.bestScore > 0) {
    std::printf(
        "shape filter (Eq. 2-3): averaging window %dx%d, kernel %dx%d, threshold offset %+.2f sd: %.0f%% of the marked "
        "elements found\n",
        sp.averageW, sp.averageH, sp.kernelW, sp.kernelH, sp.offset, m.shapeScan.bestScore);
    if (!plotsDir.empty()) {
      std::filesystem::create_directories(plotsDir);
      const auto k = (std::filesystem::path(plotsDir) / "shape-kernel-scan.png").string();
      const auto o = (std::filesystem::path(plotsDir) / "shape-offset-scan.png").string();
      core::writeShapeScanPlots(m.shapeScan, k, o);
      std::printf("plots: %s, %s\n", k.c_str(), o.c_str());
      // Each marked frame with the filter's components (red) and the marked elements (green).
      int n = 0;
      for (const auto& f : t.frames) {
        if (f.image.empty()) continue;
        cv::Mat bin = core::shapeFilter(f.image, sp), pic = f.image.clone();
        pic.setTo(cv::Scalar(0, 0, 255), bin);
        for (const auto& e : core::markedElements(f.points))
          cv::rectangle(pic,
                        cv::Rect(static_cast<int>(e.centre.x - e.width / 2), static_cast<int>(e.centre.y - e.width / 6),
                                 static_cast<int>(e.width), std::max(2, static_cast<int>(e.width / 3))),
                        cv::Scalar(0, 255, 0), 1);
        const auto path =
            (std::filesystem::path(plotsDir) / ("shape-filter-" + f.sentence + "-" + std::to_string(f.frame) + ".png"))
                .string();
        cv::imwrite(path, pic);
        if (n++ == 0) std::printf("components over the marked frames: %s ...\n", path.c_str());
      }
    }
  } else {
    std::printf("shape filter: not tuned (no marked frame with its eyes, nostrils and mouth corners)\n");
  }
  return 0;
}

/// The training checked on itself: each marked frame analysed against its marks, the colour
/// rectangles that do not separate, each finding with what to fix.
void printTrainingCheck(const core::TrainingCheckReport& r) {
  for (const auto& f : r.frames) std::printf("marked frame %s\n", f.summary().c_str());
  if (r.ok()) std::printf("training check: every marked frame found with its points on the marks; colours separate\n");
  for (const auto& line : r.findings) std::printf("training check: %s\n", line.c_str());
}

/// Draws a sentence's analysis (analysis/ID.csv) over its frames: DIR/ID_NNNNN.png.
int runOverlay(const core::Session& session, const std::string& id, const std::string& outDir) {
  const core::Sentence* s = session.find(id);
  if (!s) throw core::DataError("the session has no sentence \"" + id + "\"");
  const auto csv = session.analysisCsv(id);
  if (!std::filesystem::exists(csv))
    throw core::IoError("not analysed yet (run thead analyze first)", core::ErrorContext::inFile(csv));
  core::FaceTrack track = core::readFaceTrackCsv(csv);
  auto reader = core::VideoReader::open(session.resolve(s->video));
  std::filesystem::create_directories(outDir);
  int written = 0;
  for (const auto& f : track.frames) {
    if (f.frame >= reader->frameCount()) break;
    cv::Mat img = reader->frame(f.frame).clone();
    for (size_t i = 0; i < f.points.size(); ++i) {
      if (std::isnan(f.points[i].x)) continue;
      cv::Point p(static_cast<int>(std::lround(f.points[i].x)), static_cast<int>(std::lround(f.points[i].y)));
      cv::drawMarker(img, p, f.found ? cv::Scalar(0, 255, 255) : cv::Scalar(0, 0, 255), cv::MARKER_CROSS, 5, 1);
    }
    char label[160];
    std::snprintf(label, sizeof label, "#%lld %s rx %.1f ry %.1f rz %.1f  w %.1f h %.1f px",
                  static_cast<long long>(f.frame), f.found ? "found" : "LOST", f.pose.rotationDeg.x,
                  f.pose.rotationDeg.y, f.pose.rotationDeg.z, f.mouthWidthPx, f.mouthHeightPx);
    cv::putText(img, label, {4, img.rows - 6}, cv::FONT_HERSHEY_PLAIN, 0.8, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    char name[64];
    std::snprintf(name, sizeof name, "%s_%05lld.png", id.c_str(), static_cast<long long>(f.frame));
    cv::imwrite((std::filesystem::path(outDir) / name).string(), img);
    ++written;
  }
  std::printf("%s: %d frames of %s with the analysis drawn over them\n", outDir.c_str(), written, id.c_str());
  return 0;
}

int runAnalyze(const AnalyzeArgs& a) {
  core::Session session = core::Session::open(a.session);
  if (!a.overlay.empty()) {
    if (a.out.empty()) throw core::DataError("--overlay needs -o DIR");
    return runOverlay(session, a.overlay, a.out);
  }
  std::filesystem::path training = a.training.empty() ? session.trainingFile() : std::filesystem::path(a.training);
  if (!std::filesystem::exists(training))
    throw core::IoError(
        "no training file: mark a few frames and colour samples in the examiner's training dock (or, for a "
        "virtual-talent session, run thead analyze-train SESSION)",
        core::ErrorContext::inFile(training));
  const std::filesystem::path headDir =
      a.head.empty() ? mesh::sessionHeadDir(session.root()) : std::filesystem::path(a.head);
  core::HeadModel m = mesh::readHeadModel(headDir);
  if (headDir != mesh::genericHeadModelDir()) std::printf("head: %s (%s)\n", m.name.c_str(), headDir.c_str());
  const std::vector<glm::dvec3> pose = m.landmarkPositions(core::poseFeatures());
  core::AnalysisTraining tr = core::AnalysisTraining::read(training);
  core::CameraIntrinsics cam = cameraOf(session);
  if (a.train) {
    tr.sampleRegions(session);
    const core::FaceModel base = core::FaceModel::train(tr, pose);
    printTraining(base, tr, a.out);
    printTrainingCheck(core::checkTraining(tr, base, cam));
    return 0;
  }
  core::FaceModel model;
  {
    ConsoleProgress progress;
    core::SessionFaceModel trained =
        core::trainSessionFaceModel({session, tr, pose, cam}, core::RecordedKernelOptions{}, progress);
    model = std::move(trained.model);
    const core::RecordedKernelReport& kr = trained.kernels;
    std::printf(
        "kernels cut from the recording (%lld frames analysed): %d at the mouth corners, %d at the eye corners; "
        "%d grid nodes without frames, %d not matched\n",
        static_cast<long long>(kr.frames), kr.mouthKernels, kr.eyeKernels, kr.emptyNodes, kr.unmatchedNodes);
  }
  if (!a.video.empty()) {
    // One video (a synthesis, say) with this session's training and camera.
    if (a.out.empty()) throw core::DataError("--video needs -o OUT.csv");
    const core::VideoAnalysisResult v = core::analyzeVideo(a.video, model, cam);
    const core::FaceTrack& track = v.track;
    core::writeFaceTrackCsv(track, a.out);
    std::printf("%s: %lld frames, face found in %lld (with the mouth in %lld), %.2f ms a frame -> %s\n",
                a.video.c_str(), static_cast<long long>(track.frames.size()), static_cast<long long>(v.found),
                static_cast<long long>(v.foundWithMouth),
                track.frames.empty() ? 0.0 : 1000 * v.secondsAnalysing / track.frames.size(), a.out.c_str());
    if (track.colourGains != glm::dvec3(1.0))
      std::printf("white-balanced to the training skin: gains B %.2f G %.2f R %.2f\n", track.colourGains.x,
                  track.colourGains.y, track.colourGains.z);
    return 0;
  }
  core::BatchOptions bo;
  bo.jobs = a.jobs;
  bo.redoDone = a.redo;
  core::SessionAnalysisReport r;
  {
    ConsoleProgress progress;
    r = core::analyzeSession(session, model, cam, bo, progress, printBatchFailure);
  }
  std::printf("%s\n", r.batch.summary().c_str());
  if (r.frames)
    std::printf(
        "%lld frames, face found in %lld (%.1f%%), with the mouth in %lld (%.1f%%); %lld sentences white-balanced; "
        "%.2f ms a frame analysing (decoding excluded)\n",
        static_cast<long long>(r.frames), static_cast<long long>(r.found), 100.0 * r.found / r.frames,
        static_cast<long long>(r.foundWithMouth), 100.0 * r.foundWithMouth / r.frames,
        static_cast<long long>(r.whiteBalanced), 1000 * r.secondsAnalysing / r.frames);
  return r.batch.failed > 0 ? 1 : 0;
}

int runTrain(const std::string& sessionDir, const std::string& out, int frames) {
  core::Session session = core::Session::open(sessionDir);
  core::AnalysisTraining t = core::trainingFromTruth(session, frames);
  std::filesystem::path path = out.empty() ? session.trainingFile() : std::filesystem::path(out);
  t.write(path);
  std::printf("%s: %zu marked frames, %zu skin, %zu lip, %zu hair colour samples (from the ground truth)\n",
              path.c_str(), t.frames.size(), t.skin.size(), t.lips.size(), t.hair.size());
  return 0;
}

}  // namespace

core::CameraIntrinsics cameraOf(const core::Session& session) {
  const core::SessionCamera c = core::sessionCamera(session);
  if (!c.note.empty()) std::printf("%s\n", c.note.c_str());
  return c.camera;
}

void addAnalysisCommands(CLI::App& app, CommandRun& run) {
  auto aa = std::make_shared<AnalyzeArgs>();
  CLI::App* an = app.add_subcommand(
      "analyze", "Locate the face and measure its features in every frame of a session (analysis/ID.csv)");
  an->add_option("SESSION", aa->session, "session folder")->required();
  an->add_option("--training", aa->training, "training file (default: SESSION/analysis-training.json)");
  an->add_option("--head", aa->head,
                 "the talent's head model folder, whose pose points POSIT uses (default: SESSION/head if there, e.g. "
                 "from thead scan fit, else the generic head)");
  an->add_option("--jobs", aa->jobs, "parallel sentences (default: one per core)")->check(CLI::Range(0, 256));
  an->add_flag("--redo", aa->redo, "analyse sentences done before again");
  an->add_option("--overlay", aa->overlay, "draw a sentence's analysis over its frames instead (needs -o DIR)");
  an->add_option(
      "--video", aa->video,
      "analyse this one video (a synthesis, say) with the session's training and camera instead (needs -o OUT.csv)");
  an->add_flag(
      "--train", aa->train,
      "only derive the model from the training file and print it: colour boxes, layout, the shape filter's tuned "
      "parameters (with -o DIR: the scans of Fig. 2.18-2.19 as PNG)");
  an->add_option("-o,--output", aa->out,
                 "folder for the --overlay pictures or the --train plots, or the CSV of --video");
  an->callback([aa, &run] { run = [aa] { return runAnalyze(*aa); }; });
  auto ta = std::make_shared<std::tuple<std::string, std::string, int>>("", "", 4);
  CLI::App* tr = app.add_subcommand("analyze-train",
                                    "Write an analysis training file from a virtual-talent session's ground truth");
  tr->add_option("SESSION", std::get<0>(*ta), "virtual-talent session folder")->required();
  tr->add_option("-o,--output", std::get<1>(*ta), "training file (default: SESSION/analysis-training.json)");
  tr->add_option("--frames", std::get<2>(*ta), "frames to mark (default 4)")->check(CLI::Range(1, 100));
  tr->callback([ta, &run] { run = [ta] { return runTrain(std::get<0>(*ta), std::get<1>(*ta), std::get<2>(*ta)); }; });

  auto a = std::make_shared<StudyArgs>();
  CLI::App* p =
      app.add_subcommand("pose-study", "Pose error against feature-point error (Fig. 2.24): POSIT and solvePnP");
  p->add_option("--perturbation", a->perturbations, "feature point errors in pixels (repeatable; default 0.5 1 1.5 2)")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  p->add_option("--samples", a->samples, "combinations per perturbation (0: all 9^6 = 531441; default 20000)")
      ->check(CLI::Range(0, 10000000));
  p->add_option("--plot", a->plot, "also draw the mean angle error against the perturbation (PNG)");
  p->add_flag("--no-opencv", a->noOpenCv, "POSIT only");
  p->callback([a, &run] { run = [a] { return runStudy(*a); }; });
}

}  // namespace thead::app
