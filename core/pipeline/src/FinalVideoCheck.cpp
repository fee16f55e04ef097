// Recorded sentences synthesized with themselves left out, rendered, analysed back.
#include "thead/pipeline/FinalVideoCheck.h"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "thead/analysis/FaceTrack.h"
#include "thead/analysis/SessionAnalysis.h"
#include "thead/base/Error.h"
#include "thead/base/Statistics.h"
#include "thead/labels/LabelFormat.h"

namespace thead::core {

bool FinalVideoOptions::isValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (sentences.empty()) return fail("final video: name at least one sentence");
  if (!(closedMm >= 0) || !(chosenClosedMm >= 0)) return fail("final video: the closed thresholds must be >= 0");
  if (!(synthesis.fps >= 0)) return fail("final video: the frame rate must be >= 0 (0: the recording's)");
  return true;
}

std::string FinalVideoReport::summary() const {
  char b[400];
  std::snprintf(
      b, sizeof b,
      "final video of %zu sentences: the analysis of the MP4 correlates %.3f with the chosen samples' opening "
      "and %.3f with the recording's; %d of %d frames showing a closed sample measure closed; %zu failed; "
      "%.0f s",
      sentences.size(), chosenCorrelation, recordedCorrelation, closedMeasured, closedChosen, failures.size(), seconds);
  return b;
}

namespace {

/// The opening the script shows at each output frame: the main sample's, blended with the
/// junction's sample by its weight.
std::vector<double> chosenOpening(const TalkingHead& head, const AnimationPlan& plan) {
  std::vector<double> out;
  for (const PlayerFrame& f : plan.frames) {
    double o = f.mouth >= 0 ? head.frame(f.mouth).openingMm : NAN;
    if (f.mouthBlend >= 0) o = (1 - f.blend) * o + f.blend * head.frame(f.mouthBlend).openingMm;
    out.push_back(o);
  }
  return out;
}

/// One sentence synthesized, rendered to `video` and analysed; its three openings per frame.
FinalVideoSentence checkSentence(const TalkingHead& head, const Session& session, const FaceModel& faceModel,
                                 const CameraIntrinsics& camera, const FinalVideoOptions& o, const Sentence& sen,
                                 const std::filesystem::path& video, FinalVideoReport& report) {
  if (sen.labels.empty()) throw DataError("not labelled yet (thead session label)");
  SpeechInput in;
  in.audio = session.resolve(sen.audio.empty() ? sen.video : sen.audio);
  in.labels = readLabels(session.resolve(sen.labels));
  SynthesisOptions so = o.synthesis;
  so.excludeSentence = sen.id;
  if (so.fps == 0) so.fps = sen.fps() > 0 ? sen.fps() : 25;
  AnimationPlan plan;
  NullProgress quiet;
  synthesizeVideo(head, in, so, video, quiet, &plan);
  const VideoAnalysisResult analysed = analyzeVideo(video, faceModel, camera);
  const FaceTrack recorded = readFaceTrackCsv(session.analysisCsv(sen.id));
  const std::vector<double> chosen = chosenOpening(head, plan);
  std::vector<double> measured, chosenFound, recordedFound;
  for (size_t i = 0; i < chosen.size() && i < analysed.track.frames.size(); ++i) {
    const FaceFrame& f = analysed.track.frames[i];
    if (!f.found) continue;
    measured.push_back(f.mouthHeightMm);
    chosenFound.push_back(chosen[i]);
    const bool rec = i < recorded.frames.size() && recorded.frames[i].found;
    recordedFound.push_back(rec ? recorded.frames[i].mouthHeightMm : NAN);
    if (std::isfinite(chosen[i]) && chosen[i] <= o.chosenClosedMm)
      ++report.closedChosen, report.closedMeasured += f.mouthHeightMm <= o.closedMm;
  }
  FinalVideoSentence r;
  r.id = sen.id;
  r.frames = static_cast<int>(measured.size());
  r.chosenCorrelation = pearson(measured, chosenFound);
  r.recordedCorrelation = pearson(measured, recordedFound);
  return r;
}

}  // namespace

FinalVideoReport checkFinalVideo(const TalkingHead& head, const Session& session, const FaceModel& faceModel,
                                 const CameraIntrinsics& camera, const FinalVideoOptions& o, ProgressSink& progress) {
  std::string why;
  if (!o.isValid(&why)) throw DataError(why);
  const auto t0 = std::chrono::steady_clock::now();
  FinalVideoReport report;
  const bool temporary = o.workDir.empty();
  const std::filesystem::path dir =
      temporary
          ? std::filesystem::temp_directory_path() /
                ("thead-final-video-" + std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()))
          : o.workDir;
  std::filesystem::create_directories(dir);
  double chosenSum = 0, recordedSum = 0;
  int chosenN = 0, recordedN = 0;
  for (size_t k = 0; k < o.sentences.size(); ++k) {
    if (progress.cancelRequested()) break;
    progress.report(static_cast<double>(k) / o.sentences.size(), "final video: " + o.sentences[k]);
    const Sentence* sen = session.find(o.sentences[k]);
    if (!sen) {
      report.failures.push_back(o.sentences[k] + ": not in the session");
      continue;
    }
    try {
      FinalVideoSentence r = checkSentence(head, session, faceModel, camera, o, *sen, dir / (sen->id + ".mp4"), report);
      if (std::isfinite(r.chosenCorrelation)) chosenSum += r.chosenCorrelation, ++chosenN;
      if (std::isfinite(r.recordedCorrelation)) recordedSum += r.recordedCorrelation, ++recordedN;
      report.sentences.push_back(r);
    } catch (const Error& e) {
      report.failures.push_back(sen->id + ": " + e.what());
    }
  }
  if (temporary) std::filesystem::remove_all(dir);
  report.chosenCorrelation = chosenN ? chosenSum / chosenN : NAN;
  report.recordedCorrelation = recordedN ? recordedSum / recordedN : NAN;
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  progress.report(1.0, "final video");
  return report;
}

}  // namespace thead::core
