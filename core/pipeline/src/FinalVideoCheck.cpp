// Recorded sentences synthesized with themselves left out, rendered, analysed back.
#include "thead/pipeline/FinalVideoCheck.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>

#include <opencv2/imgproc.hpp>

#include "thead/analysis/FaceTrack.h"
#include "thead/analysis/SessionAnalysis.h"
#include "thead/base/Error.h"
#include "thead/base/Random.h"
#include "thead/base/Statistics.h"
#include "thead/labels/LabelFormat.h"
#include "thead/media/VideoReader.h"
#include "thead/model/GenericHead.h"
#include "thead/player/LowerFace.h"
#include "thead/player/TalkingHead.h"

namespace thead::core {

bool FinalVideoOptions::isValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (sentences.empty()) return fail("final video: name at least one sentence");
  if (!(closedMm >= 0) || !(chosenClosedMm >= 0)) return fail("final video: the closed thresholds must be >= 0");
  if (!(synthesis.fps >= 0)) return fail("final video: the frame rate must be >= 0 (0: the recording's)");
  if (!stripsDir.empty() && !strips.isValid(why)) return false;
  if (baseFramesPerSentence < 0) return fail("final video: base frames per sentence must be >= 0");
  if (!(baseWrongLevels > 0)) return fail("final video: the base frames' wrong-pixel threshold must be > 0");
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

std::string FinalVideoReport::lowerFaceSummary() const {
  char b[800];
  std::snprintf(b, sizeof b,
                "lower face: the video's chin correlates %.3f with the chosen samples' chin and %.3f with the "
                "recording's; it moves %.2f mm (sd; the recording %.2f); inside minus outside the mouth mask's "
                "border %+.1f grey levels (recording %+.1f), detail inside / outside %.2f (recording %.2f); the "
                "video's detail inside the mask %.2f of the recording's, outside %.2f; the lips' sharpness %.2f of "
                "the recording's, the skin's %.2f inside the mask and %.2f outside",
                lowerFace.chinChosenCorrelation, lowerFace.chinRecordedCorrelation, lowerFace.chinSpread,
                lowerFace.recordedChinSpread, lowerFace.meanStep, lowerFace.recordedMeanStep, lowerFace.detailRatio,
                lowerFace.recordedDetailRatio, lowerFace.insideDetailOfRecording, lowerFace.outsideDetailOfRecording,
                lowerFace.lipSharpnessOfRecording, lowerFace.skinInsideSharpnessOfRecording,
                lowerFace.skinOutsideSharpnessOfRecording);
  return b;
}

std::string FinalVideoReport::colourSummary() const {
  char b[600];
  std::snprintf(b, sizeof b,
                "colour, video minus recording (grey levels): the face outside the mouth mask B-G %+.1f R-G %+.1f; "
                "the skin inside it B-G %+.1f R-G %+.1f; the lips R-G %+.1f, against the skin inside %+.1f",
                lowerFace.outsideBlueCast, lowerFace.outsideRedCast, lowerFace.insideBlueCast, lowerFace.insideRedCast,
                lowerFace.lipsRedCast, lowerFace.lipsRedAgainstSkin);
  return b;
}

std::string FinalVideoReport::baseFrameSummary() const {
  char b[400];
  std::snprintf(b, sizeof b,
                "base frames: %d drawn alone against their recordings are off by %.1f grey levels inside the crop "
                "and %.1f outside it; %.1f%% of the frame outside the crop is wrong (hair, shoulders left to the "
                "backdrop)",
                baseFrames.frames, baseFrames.insideError, baseFrames.outsideError,
                100.0 * baseFrames.outsideWrongShare);
  return b;
}

namespace {

/// Sums of the base frames' errors over the sentences (BaseFrameFigures once divided).
struct BaseFrameSums {
  int frames = 0;
  double inside = 0, outside = 0, wrong = 0;
  int64_t insidePixels = 0, outsidePixels = 0;
};

/// A few of the plan's base frames (evenly spread) drawn alone and compared with the recorded
/// frames they come from.
void measureBaseFrames(const TalkingHead& head, const Session& session, const AnimationPlan& plan,
                       const FinalVideoOptions& o, BaseFrameSums& sums) {
  if (!head.hasBaseFace() || o.baseFramesPerSentence == 0 || plan.frames.empty()) return;
  const auto& modelParts = head.database().parts();
  const auto base =
      std::find_if(modelParts.begin(), modelParts.end(), [](const ModelPart& p) { return p.name == parts::kBase; });
  if (base == modelParts.end()) return;
  const cv::Size cropSize(base->view.width, base->view.height);  // every base crop's size
  const int n = std::min<int>(o.baseFramesPerSentence, static_cast<int>(plan.frames.size()));
  for (int k = 0; k < n; ++k) {
    const int64_t id = plan.frames[(2 * k + 1) * plan.frames.size() / (2 * n)].base;
    if (id < 0) continue;
    const ModelFrame& mf = head.frame(id);
    const Sentence* from = session.find(mf.sentence);
    const auto origin = head.database().sampleOrigin(parts::kBase, id);
    if (!from || !origin) continue;
    auto reader = VideoReader::open(session.resolve(from->video));
    if (mf.frame < 0 || mf.frame >= reader->frameCount()) continue;
    cv::Mat recorded = reader->frame(mf.frame), drawn = renderBaseFrame(head, id);
    if (recorded.size() != drawn.size()) continue;
    if (recorded.channels() == 1) cv::cvtColor(recorded, recorded, cv::COLOR_GRAY2BGR);
    cv::Mat a, b, diff;
    cv::cvtColor(drawn, a, cv::COLOR_BGR2GRAY), cv::cvtColor(recorded, b, cv::COLOR_BGR2GRAY);
    cv::absdiff(a, b, diff);
    const cv::Rect r = cv::Rect(*origin, cropSize) & cv::Rect(0, 0, diff.cols, diff.rows);
    cv::Mat inside = cv::Mat::zeros(diff.size(), CV_8U);
    inside(r).setTo(255);
    const int64_t in = r.area(), out = static_cast<int64_t>(diff.total()) - in;
    const double inSum = cv::sum(diff(r))[0];
    sums.inside += inSum;
    sums.outside += cv::sum(diff)[0] - inSum;
    cv::Mat wrong = (diff > o.baseWrongLevels) & ~inside;
    sums.wrong += cv::countNonZero(wrong);
    sums.insidePixels += in, sums.outsidePixels += out;
    ++sums.frames;
  }
}

BaseFrameFigures baseFrameFigures(const BaseFrameSums& s) {
  BaseFrameFigures f;
  f.frames = s.frames;
  if (s.insidePixels > 0) f.insideError = s.inside / static_cast<double>(s.insidePixels);
  if (s.outsidePixels > 0) {
    f.outsideError = s.outside / static_cast<double>(s.outsidePixels);
    f.outsideWrongShare = s.wrong / static_cast<double>(s.insidePixels + s.outsidePixels);
  } else if (s.frames > 0) {
    f.outsideError = 0, f.outsideWrongShare = 0;
  }
  return f;
}

/// The chin of the samples the script shows at each output frame (blended as the opening is).
std::vector<double> chosenChin(const TalkingHead& head, const AnimationPlan& plan, const LowerFaceMeter& meter) {
  const PartView& view = head.overlay(parts::kMouth)->view();
  auto chin = [&](int64_t id) {
    auto s = head.database().sample(parts::kMouth, id);
    return s ? measureChinMm(*s, view, meter.mouthCentreMm()) : NAN;
  };
  std::vector<double> out;
  for (const PlayerFrame& f : plan.frames) {
    double c = f.mouth >= 0 ? chin(f.mouth) : NAN;
    if (f.mouthBlend >= 0 && f.blend > 0) c = (1 - f.blend) * c + f.blend * chin(f.mouthBlend);
    out.push_back(c);
  }
  return out;
}

/// The lower-face figures of one sentence: its video and its recording read frame by frame,
/// normalized at their analysed poses into the meter's view.
void measureLowerFace(const TalkingHead& head, const Session& session, const Sentence& sen,
                      const std::filesystem::path& video, const FaceTrack& analysed, const FaceTrack& recorded,
                      const AnimationPlan& plan, FinalVideoSentence& r) {
  const PartOverlay* mouth = head.overlay(parts::kMouth);
  if (!mouth) return;
  // A fixed ruler, the generic head's mouth part, whatever head the model was built on; the
  // border is the model's own mask's.
  static const HeadModel ruler = buildGenericHead();
  const LowerFaceMeter meter(ruler, mouth->alpha(), mouth->view());
  const std::vector<double> chosen = chosenChin(head, plan, meter);
  auto out = VideoReader::open(video);
  auto rec = VideoReader::open(session.resolve(sen.video));
  std::vector<double> chin, chinChosen, chinRec, chinRecAll, step, recStep, ratio, recRatio;
  double inVideo = 0, inRec = 0, outVideo = 0, outRec = 0;                    // detail summed over frames seen in both
  double lipsVideo = 0, lipsRec = 0;                                          // lip sharpness summed likewise
  SkinSharpness skinVideo{0, 0}, skinRec{0, 0};                               // and the skin's
  std::vector<double> blueOut, redOut, blueIn, redIn, redLips, lipsOverSkin;  // video - recording, per frame
  const int64_t n = std::min<int64_t>(
      {out->frameCount(), static_cast<int64_t>(analysed.frames.size()), static_cast<int64_t>(chosen.size())});
  for (int64_t i = 0; i < n; ++i) {
    const FaceFrame& f = analysed.frames[i];
    const bool haveRec =
        i < static_cast<int64_t>(recorded.frames.size()) && recorded.frames[i].found && i < rec->frameCount();
    double recChin = NAN, recLips = NAN;
    SkinSharpness recSkin;
    MaskBorderStats rb;
    FaceColours recColours;
    if (haveRec) {
      const cv::Mat v = meter.normalize(rec->frame(i), recorded.frames[i].pose, head.camera());
      recChin = meter.chinMm(v);
      rb = meter.border(v);
      recLips = meter.lipSharpness(v);
      recSkin = meter.skinSharpness(v);
      recColours = meter.colours(v);
      chinRecAll.push_back(recChin);
    }
    if (!f.found) continue;
    const cv::Mat v = meter.normalize(out->frame(i), f.pose, head.camera());
    const MaskBorderStats ob = meter.border(v);
    const double lips = meter.lipSharpness(v);
    if (std::isfinite(lips) && std::isfinite(recLips)) lipsVideo += lips, lipsRec += recLips;
    const SkinSharpness skin = meter.skinSharpness(v);
    if (std::isfinite(skin.inside) && std::isfinite(recSkin.inside))
      skinVideo.inside += skin.inside, skinRec.inside += recSkin.inside;
    if (std::isfinite(skin.outside) && std::isfinite(recSkin.outside))
      skinVideo.outside += skin.outside, skinRec.outside += recSkin.outside;
    if (haveRec) {
      const FaceColours c = meter.colours(v);
      auto blue = [](const cv::Vec3d& x) { return x[0] - x[1]; };
      auto red = [](const cv::Vec3d& x) { return x[2] - x[1]; };
      blueOut.push_back(blue(c.outside) - blue(recColours.outside));
      redOut.push_back(red(c.outside) - red(recColours.outside));
      blueIn.push_back(blue(c.skinInside) - blue(recColours.skinInside));
      redIn.push_back(red(c.skinInside) - red(recColours.skinInside));
      redLips.push_back(red(c.lips) - red(recColours.lips));
      lipsOverSkin.push_back((red(c.lips) - red(c.skinInside)) - (red(recColours.lips) - red(recColours.skinInside)));
    }
    chin.push_back(meter.chinMm(v));
    chinChosen.push_back(chosen[i]);
    chinRec.push_back(recChin);
    step.push_back(ob.meanStep()), ratio.push_back(ob.detailRatio());
    recStep.push_back(rb.meanStep()), recRatio.push_back(rb.detailRatio());
    if (std::isfinite(ob.insideDetail) && std::isfinite(rb.insideDetail) && std::isfinite(ob.outsideDetail) &&
        std::isfinite(rb.outsideDetail))
      inVideo += ob.insideDetail, inRec += rb.insideDetail, outVideo += ob.outsideDetail, outRec += rb.outsideDetail;
  }
  LowerFaceFigures& l = r.lowerFace;
  l.chinChosenCorrelation = pearson(chin, chinChosen);
  l.chinRecordedCorrelation = pearson(chin, chinRec);
  l.chinSpread = finiteStandardDeviation(chin);
  l.recordedChinSpread = finiteStandardDeviation(chinRecAll);
  l.meanStep = finiteMean(step), l.recordedMeanStep = finiteMean(recStep);
  l.detailRatio = finiteMean(ratio), l.recordedDetailRatio = finiteMean(recRatio);
  if (inRec > 0 && outRec > 0)
    l.insideDetailOfRecording = inVideo / inRec, l.outsideDetailOfRecording = outVideo / outRec;
  if (lipsRec > 0) l.lipSharpnessOfRecording = lipsVideo / lipsRec;
  if (skinRec.inside > 0) l.skinInsideSharpnessOfRecording = skinVideo.inside / skinRec.inside;
  if (skinRec.outside > 0) l.skinOutsideSharpnessOfRecording = skinVideo.outside / skinRec.outside;
  l.outsideBlueCast = finiteMean(blueOut), l.outsideRedCast = finiteMean(redOut);
  l.insideBlueCast = finiteMean(blueIn), l.insideRedCast = finiteMean(redIn);
  l.lipsRedCast = finiteMean(redLips), l.lipsRedAgainstSkin = finiteMean(lipsOverSkin);
}

LowerFaceFigures meanFigures(const std::vector<FinalVideoSentence>& sentences) {
  LowerFaceFigures m;
  for (double LowerFaceFigures::*f :
       {&LowerFaceFigures::chinChosenCorrelation, &LowerFaceFigures::chinRecordedCorrelation,
        &LowerFaceFigures::chinSpread, &LowerFaceFigures::recordedChinSpread, &LowerFaceFigures::meanStep,
        &LowerFaceFigures::recordedMeanStep, &LowerFaceFigures::detailRatio, &LowerFaceFigures::recordedDetailRatio,
        &LowerFaceFigures::insideDetailOfRecording, &LowerFaceFigures::outsideDetailOfRecording,
        &LowerFaceFigures::lipSharpnessOfRecording, &LowerFaceFigures::skinInsideSharpnessOfRecording,
        &LowerFaceFigures::skinOutsideSharpnessOfRecording, &LowerFaceFigures::outsideBlueCast,
        &LowerFaceFigures::outsideRedCast, &LowerFaceFigures::insideBlueCast, &LowerFaceFigures::insideRedCast,
        &LowerFaceFigures::lipsRedCast, &LowerFaceFigures::lipsRedAgainstSkin}) {
    std::vector<double> v;
    for (const auto& s : sentences) v.push_back(s.lowerFace.*f);
    m.*f = finiteMean(v);
  }
  return m;
}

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

/// The number of each sentence's pair of strips: the sentences' order for the first set (order
/// seed 0), a drawn order for another, so that a judge who has read one key cannot tell a pair's
/// sentence by its place.
std::vector<int> pairNumbers(size_t sentences, uint64_t orderSeed) {
  std::vector<int> n(sentences);
  for (size_t i = 0; i < sentences; ++i) n[i] = static_cast<int>(i) + 1;
  if (orderSeed == 0) return n;
  SplitMix64 rng(orderSeed * 0xD1B54A32D192ED03ULL + 1);
  for (size_t i = sentences; i > 1; --i) std::swap(n[i - 1], n[static_cast<size_t>(rng.uniform() * i) % i]);
  return n;
}

/// The key of the blind strips: pair, sentence, which strip (A on top, B below) is the synthesis.
void writeStripKey(const std::filesystem::path& file, std::vector<BlindStripKey> keys) {
  std::sort(keys.begin(), keys.end(), [](const BlindStripKey& a, const BlindStripKey& b) { return a.pair < b.pair; });
  std::FILE* f = std::fopen(file.c_str(), "w");
  if (!f) throw IoError("cannot write the strips' key", ErrorContext::inFile(file));
  std::fprintf(f, "pair\tsentence\tsynthesis\n");
  for (const BlindStripKey& k : keys)
    std::fprintf(f, "%d\t%s\t%s\n", k.pair, k.sentence.c_str(), k.synthesisOnTop ? "A" : "B");
  if (std::fclose(f) != 0) throw IoError("cannot write the strips' key", ErrorContext::inFile(file));
}

/// The recording most of the plan's base frames come from ("" when none has a base frame).
std::string baseRecordingOf(const TalkingHead& head, const AnimationPlan& plan) {
  std::map<std::string, int> count;
  for (const PlayerFrame& f : plan.frames)
    if (f.base >= 0) ++count[head.frame(f.base).sentence];
  std::string best;
  int most = 0;
  for (const auto& [id, n] : count)
    if (n > most) best = id, most = n;
  return best;
}

/// One sentence synthesized, rendered to `video` and analysed; its three openings per frame.
FinalVideoSentence checkSentence(const TalkingHead& head, const Session& session, const FaceModel& faceModel,
                                 const CameraIntrinsics& camera, const FinalVideoOptions& o, const Sentence& sen,
                                 const std::filesystem::path& video, int pair, FinalVideoReport& report,
                                 BaseFrameSums& baseSums) {
  if (sen.labels.empty()) throw DataError("not labelled yet (thead session label)");
  SpeechInput in;
  in.audio = session.resolve(sen.audio.empty() ? sen.video : sen.audio);
  in.labels = readLabels(session.resolve(sen.labels));
  SynthesisOptions so = o.synthesis;
  so.excludeSentence = sen.id;
  // Each sentence its own seed: its base frames come from another recording than the next one's,
  // so no one recording's light and head motion runs through every video.
  for (unsigned char c : sen.id) so.seed = (so.seed ^ c) * 0x100000001B3ull;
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
  r.baseRecording = baseRecordingOf(head, plan);
  if (o.lowerFace) measureLowerFace(head, session, sen, video, analysed.track, recorded, plan, r);
  measureBaseFrames(head, session, plan, o, baseSums);
  if (!o.stripsDir.empty()) {
    char name[32];
    std::snprintf(name, sizeof name, "pair-%02d.png", pair);
    report.strips.push_back(writeBlindStrips(video, analysed.track, session.resolve(sen.video), recorded, sen.id,
                                             o.stripsDir / name, so.seed, o.strips));
    report.strips.back().pair = pair;
  }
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
  BaseFrameSums baseSums;
  const std::vector<int> pairs = pairNumbers(o.sentences.size(), o.strips.orderSeed);
  for (size_t k = 0; k < o.sentences.size(); ++k) {
    if (progress.cancelRequested()) break;
    progress.report(static_cast<double>(k) / o.sentences.size(), "final video: " + o.sentences[k]);
    const Sentence* sen = session.find(o.sentences[k]);
    if (!sen) {
      report.failures.push_back(o.sentences[k] + ": not in the session");
      continue;
    }
    try {
      FinalVideoSentence r = checkSentence(head, session, faceModel, camera, o, *sen, dir / (sen->id + ".mp4"),
                                           pairs[k], report, baseSums);
      report.sentences.push_back(r);
    } catch (const Error& e) {
      report.failures.push_back(sen->id + ": " + e.what());
    }
  }
  if (temporary) std::filesystem::remove_all(dir);
  if (!o.stripsDir.empty()) writeStripKey(o.stripsDir / "key.tsv", report.strips);
  std::vector<double> chosen, recorded;
  for (const auto& r : report.sentences)
    chosen.push_back(r.chosenCorrelation), recorded.push_back(r.recordedCorrelation);
  report.chosenCorrelation = finiteMean(chosen);
  report.recordedCorrelation = finiteMean(recorded);
  report.lowerFace = meanFigures(report.sentences);
  report.baseFrames = baseFrameFigures(baseSums);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  progress.report(1.0, "final video");
  return report;
}

}  // namespace thead::core
