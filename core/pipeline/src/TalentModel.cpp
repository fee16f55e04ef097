#include "thead/pipeline/TalentModel.h"

#include <chrono>
#include <filesystem>

#include "thead/analysis/FaceAnalysis.h"
#include "thead/base/Error.h"
#include "thead/talent/TalentTraining.h"

namespace thead::core {

namespace fs = std::filesystem;

bool TalentModelOptions::isValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  std::string w;
  if (!record.empty() && !recording.isValid(&w)) return bad("recording: " + w);
  if (labels == LabelSource::Aligner && !labelling.isValid(&w)) return bad("labelling: " + w);
  if (analysis == AnalysisSource::Images && !kernels.isValid(&w)) return bad("kernels: " + w);
  if (analysis == AnalysisSource::Images && !analysing.isValid(&w)) return bad("analysis: " + w);
  if (truthTrainingFrames < 0 || truthTrainingFrames > 100) return bad("truth training frames must be 0..100");
  if (!build.isValid(&w)) return bad("build: " + w);
  if (grain && !grainOptions.isValid(&w)) return bad(w);
  return true;
}

TalentModelOptions TalentModelOptions::virtualTalentTruth(std::vector<std::string> sentences,
                                                          const TalentRecordOptions& recording) {
  TalentModelOptions o;
  o.record = std::move(sentences);
  o.recording = recording;
  o.labels = LabelSource::Session;
  o.analysis = AnalysisSource::Truth;
  return o;
}

double TalentModelReport::secondsOf(const std::string& stage) const {
  for (const auto& s : stages)
    if (s.stage == stage) return s.seconds;
  return 0.0;
}

namespace {

using Clock = std::chrono::steady_clock;
using FailureSink = std::function<void(const BatchFailure&)>;

/// The share of the whole job each stage that runs takes, for the progress bar.
struct ProgressPlan {
  double record = 0, label = 0, analyse = 0, build = 0;

  static ProgressPlan of(const TalentModelOptions& o) {
    ProgressPlan p;
    p.record = o.record.empty() ? 0 : 4;
    p.label = o.labels == LabelSource::Aligner ? 2 : 0;
    p.analyse = o.analysis == AnalysisSource::Images ? 3 : 0;
    p.build = 3;
    const double sum = p.record + p.label + p.analyse + p.build;
    p.record /= sum, p.label /= sum, p.analyse /= sum, p.build /= sum;
    return p;
  }
};

/// Times a stage into the report.
template <typename F>
void timed(TalentModelReport& report, const std::string& stage, F&& f) {
  const auto t0 = Clock::now();
  f();
  report.stages.push_back({stage, std::chrono::duration<double>(Clock::now() - t0).count()});
}

TalentRecordReport recordStage(const TalentModelInputs& in, const TalentModelOptions& o, ProgressSink& progress,
                               const FailureSink& onFailure) {
  return recordTalentSession(in.session, o.record, in.head, o.recording, progress, onFailure);
}

LabelSessionReport labelStage(Session& session, const TalentModelOptions& o, ProgressSink& progress,
                              const FailureSink& onFailure) {
  return labelSession(session, o.labelling, progress, onFailure);
}

/// The training file: the session's, or one marked from its ground truth where it has none.
AnalysisTraining trainingStage(const Session& session, const TalentModelOptions& o, std::vector<std::string>& notes) {
  const fs::path file = session.trainingFile();
  if (!fs::exists(file)) {
    if (o.truthTrainingFrames == 0)
      throw IoError("no training file: mark a few frames and colour samples in the examiner's training dock",
                    ErrorContext::inFile(file));
    trainingFromTruth(session, o.truthTrainingFrames).write(file);
    notes.push_back("training file marked from the ground truth on " + std::to_string(o.truthTrainingFrames) +
                    " frames: " + file.string());
  }
  return AnalysisTraining::read(file);
}

SessionAnalysisReport analyseStage(Session& session, const TalentModelInputs& in, const TalentModelOptions& o,
                                   const CameraIntrinsics& camera, ProgressSink& progress, const FailureSink& onFailure,
                                   TalentModelReport& report) {
  AnalysisTraining training = trainingStage(session, o, report.notes);
  SubProgress training01(progress, 0.0, 0.3);
  SessionFaceModel face = trainSessionFaceModel(
      {session, std::move(training), in.head.landmarkPositions(poseFeatures()), camera}, o.kernels, training01);
  report.kernels = face.kernels;
  SubProgress frames(progress, 0.3, 1.0);
  return analyzeSession(session, face.model, camera, o.analysing, frames, onFailure);
}

BuildModelReport buildStage(const Session& session, const TalentModelInputs& in, const TalentModelOptions& o,
                            const CameraIntrinsics& camera, ProgressSink& progress, const FailureSink& onFailure) {
  const MaskContours contours = in.contours ? *in.contours : defaultMaskContours(in.head);
  return buildModel({session, camera, in.head, contours, in.model}, o.build, progress, onFailure);
}

}  // namespace

TalentModelReport createTalentModel(const TalentModelInputs& in, const TalentModelOptions& o, ProgressSink& progress,
                                    const FailureSink& onFailure) {
  std::string why;
  if (!o.isValid(&why)) throw DataError("talent model options: " + why);
  const ProgressPlan plan = ProgressPlan::of(o);
  TalentModelReport report;
  double at = 0;
  auto stageProgress = [&](double share) {
    SubProgress p(progress, at, at + share);
    at += share;
    return p;
  };
  auto stop = [&](bool cancelled) { return report.cancelled = cancelled || progress.cancelRequested(); };

  if (!o.record.empty()) {
    SubProgress p = stageProgress(plan.record);
    timed(report, "record", [&] { report.recording = recordStage(in, o, p, onFailure); });
    if (stop(report.recording->batch.cancelled)) return report;
  }
  Session session = Session::open(in.session);
  report.camera = sessionCamera(session);
  if (!report.camera.note.empty()) report.notes.push_back(report.camera.note);

  if (o.labels == LabelSource::Aligner) {
    SubProgress p = stageProgress(plan.label);
    timed(report, "label", [&] { report.labelling = labelStage(session, o, p, onFailure); });
    if (stop(report.labelling->batch.cancelled)) return report;
  }
  if (o.analysis == AnalysisSource::Truth) {
    report.truthCopied = truthAsAnalysis(session);
  } else {
    SubProgress p = stageProgress(plan.analyse);
    timed(report, "analyse",
          [&] { report.analysis = analyseStage(session, in, o, report.camera.camera, p, onFailure, report); });
    if (stop(report.analysis->batch.cancelled)) return report;
  }
  SubProgress p = stageProgress(plan.build);
  timed(report, "build", [&] { report.build = buildStage(session, in, o, report.camera.camera, p, onFailure); });
  if (stop(report.build.cancelled) || !o.grain || !o.build.baseFace || report.build.built + report.build.resumed == 0)
    return report;
  timed(report, "grain", [&] {
    const TalkingHead head = TalkingHead::open(in.model, in.head);
    NullProgress quiet;  // a second or two: no share of the bar
    report.grain = calibrateGrain(head, session, o.grainOptions, quiet);
    writeGrain(in.model, *report.grain);
  });
  return report;
}

}  // namespace thead::core
