#pragma once
// A talent model from a recording session in one call (thesis ch. 2 end to end): record the
// virtual talent (or take a session of recordings imported before), label it with the aligner
// (or keep its labels), learn the face from the training file and analyse every frame (or take
// the virtual talent's ground truth as the analysis), then build the model folder. Each stage
// is the subsystem's own facade, resumable as it is; a stage's failures are reported in its
// report and the next stage goes on with what succeeded.

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "thead/analysis/SessionAnalysis.h"
#include "thead/base/Progress.h"
#include "thead/database/BuildModel.h"
#include "thead/model/HeadModel.h"
#include "thead/model/MaskContours.h"
#include "thead/player/Grain.h"
#include "thead/speech/LabelSession.h"
#include "thead/talent/RecordTalent.h"

namespace thead::core {

/// Where the labels of the model come from.
enum class LabelSource {
  Aligner,  ///< the aligner (labelSession; resumable: sentences labelled before are kept)
  Session,  ///< the session's labels as they are (the virtual talent's exact ones, GRID's .align)
};

/// Where the analysis (analysis/ID.csv) comes from.
enum class AnalysisSource {
  Images,  ///< the image analysis: the face model trained on the session, every frame analysed
  Truth,   ///< the virtual talent's ground truth copied as the analysis (truthAsAnalysis), to test what follows
};

struct TalentModelOptions {
  /// Sentences the virtual talent records first (talentSentences; a line that is one
  /// Expr(...) marker is recorded as an expression). Empty (the default): the session exists.
  std::vector<std::string> record;
  TalentRecordOptions recording;  ///< how the talent records (size, rate, seed, renderer)
  LabelSource labels = LabelSource::Aligner;
  LabelSessionOptions labelling;  ///< the aligner's options (LabelSource::Aligner)
  AnalysisSource analysis = AnalysisSource::Images;
  /// A session with ground truth but no training file (analysis-training.json) gets one
  /// marked from its truth on this many frames (trainingFromTruth); 0: a missing training
  /// file is an error.
  int truthTrainingFrames = 4;
  RecordedKernelOptions kernels;  ///< kernels cut from the recording (AnalysisSource::Images)
  BatchOptions analysing;         ///< jobs, redo (AnalysisSource::Images)
  BuildModelOptions build;        ///< the model's compression, PCA, lookup level, ...
  /// After the build, measure the grain the 2.5D renderer adds back (calibrateGrain; written to
  /// MODEL/grain.json). Default on; off with build.baseFace off.
  bool grain = true;
  GrainOptions grainOptions;

  bool isValid(std::string* why = nullptr) const;

  /// The virtual talent records `sentences` and its exact truth is the model's labels and
  /// analysis (what tests and benchmarks of the stages after the analysis build on).
  static TalentModelOptions virtualTalentTruth(std::vector<std::string> sentences,
                                               const TalentRecordOptions& recording);
};

struct TalentModelInputs {
  std::filesystem::path session;  ///< the session folder (created when recording)
  std::filesystem::path model;    ///< the model folder to build (resumes an interrupted build)
  const HeadModel& head;          ///< the head model the talent is analysed and normalized on
  /// The parts' mask contours; nullopt: defaultMaskContours(head).
  std::optional<MaskContours> contours;
};

/// One stage's wall time.
struct StageTime {
  std::string stage;
  double seconds = 0;
};

struct TalentModelReport {
  std::optional<TalentRecordReport> recording;    ///< when it recorded
  std::optional<LabelSessionReport> labelling;    ///< when it aligned
  std::optional<SessionAnalysisReport> analysis;  ///< when it analysed the images
  std::optional<RecordedKernelReport> kernels;    ///< ... and the kernels it cut first
  int truthCopied = 0;                            ///< sentences whose truth became the analysis
  SessionCamera camera;                           ///< the camera every stage used
  BuildModelReport build;
  std::optional<GrainReport> grain;  ///< when it measured the grain
  std::vector<StageTime> stages;     ///< in the order they ran
  std::vector<std::string> notes;    ///< what was assumed (a camera, a training file from the truth)
  bool cancelled = false;            ///< a stage was cancelled; those after it did not run

  /// The wall time of a stage ("record", "label", "analyse", "build", "grain"); 0 when it did not run.
  double secondsOf(const std::string& stage) const;
};

/// Runs the stages on the session in inputs.session and builds inputs.model. onFailure, if
/// set, is told each sentence that fails in any stage (as it happens). Throws DataError for
/// invalid options and what the stages' facades throw (no sentence left to build, an
/// unreadable training file, a missing acoustic model).
TalentModelReport createTalentModel(const TalentModelInputs& inputs, const TalentModelOptions& options,
                                    ProgressSink& progress,
                                    const std::function<void(const BatchFailure&)>& onFailure = {});

}  // namespace thead::core
