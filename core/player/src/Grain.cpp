#include "thead/player/Grain.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "thead/base/Error.h"
#include "thead/base/JsonFields.h"
#include "thead/media/VideoReader.h"
#include "thead/player/LowerFace.h"
#include "thead/player/PartOverlay.h"

namespace thead::core {

namespace fs = std::filesystem;

bool GrainOptions::isValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (frames < 1) return fail("grain: at least one frame to measure on");
  if (framesPerSentence < 1) return fail("grain: at least one frame of each sentence visited");
  if (!(detailSigmaPx > 0)) return fail("grain: the detail's sigma must be > 0");
  if (!(maxSd >= 0) || maxSd > 64) return fail("grain: the largest sd must be 0..64 grey levels");
  if (parts.empty()) return fail("grain: no part to measure");
  return true;
}

std::string GrainReport::summary() const {
  std::string s = "grain:";
  for (const PartGrain& p : parts) {
    char b[320];
    std::snprintf(b, sizeof b,
                  " %s %.2f grey levels (detail %.2f rendered against %.2f recorded, the recorded texture kept %.2f",
                  p.part.c_str(), p.sd, p.renderedDetail, p.recordedDetail, p.textureCorrelation);
    s += b;
    if (std::isfinite(p.blueShift))
      std::snprintf(b, sizeof b, ", colour off the recording's B-G %+.1f R-G %+.1f", p.blueShift, p.redShift), s += b;
    std::snprintf(b, sizeof b, ", %d frames);", p.frames);
    s += b;
  }
  if (parts.empty()) s += " no part measured;";
  s.pop_back();
  if (!problems.empty()) s += "; " + std::to_string(problems.size()) + " not read";
  return s;
}

namespace {

/// The model frames measured: up to framesPerSentence of each of evenly spread sentences,
/// evenly spread within it, sentence by sentence (frames of one video read together).
std::vector<const ModelFrame*> pickFrames(const TalkingHead& head, const GrainOptions& o) {
  std::map<std::string, std::vector<const ModelFrame*>> bySentence;
  for (const ModelFrame& f : head.frames()) bySentence[f.sentence].push_back(&f);
  std::vector<const std::vector<const ModelFrame*>*> sentences;
  for (const auto& [id, frames] : bySentence) sentences.push_back(&frames);
  const int want = (o.frames + o.framesPerSentence - 1) / o.framesPerSentence;
  const int n = std::min<int>(want, static_cast<int>(sentences.size()));
  std::vector<const ModelFrame*> out;
  for (int i = 0; i < n && static_cast<int>(out.size()) < o.frames; ++i) {
    const auto& frames = *sentences[static_cast<size_t>(i) * sentences.size() / n];
    const int k = std::min<int>(o.framesPerSentence, static_cast<int>(frames.size()));
    for (int j = 0; j < k && static_cast<int>(out.size()) < o.frames; ++j)
      out.push_back(frames[(2 * j + 1) * frames.size() / (2 * k)]);
  }
  return out;
}

/// Where a part drawn at the pose is opaque: a white sample drawn on black, no colour match.
cv::Mat opaqueRegion(const PartOverlay& overlay, const Pose& pose, const CameraIntrinsics& camera, cv::Size size) {
  cv::Mat canvas(size, CV_8UC3, cv::Scalar::all(0));
  const cv::Mat white(overlay.view().height, overlay.view().width, CV_8UC3, cv::Scalar::all(255));
  OverlayBlend plain;
  plain.matchColour = false;
  overlay.draw(canvas, white, pose, camera, plain);
  cv::Mat grey, mask;
  cv::cvtColor(canvas, grey, cv::COLOR_BGR2GRAY);
  cv::compare(grey, 250, mask, cv::CMP_GE);
  return mask;
}

constexpr double kTrialSd = 2.0;  // grey levels: the grain the second rendering of each frame gets

struct Sums {
  int frames = 0;
  double recorded = 0, rendered = 0, trial = 0;  // summed detail: the recording, without grain, with kTrialSd
  double texture = 0;                            // summed detailCorrelation of the plain rendering
  int textured = 0;                              // frames it was measured on
  double blue = 0, red = 0;                      // summed (B - G) and (R - G), rendered - recording
};

/// One recorded frame re-rendered part by part: the frame with the part's own sample drawn over
/// it at its pose (without grain and with kTrialSd of it, as the renderer draws it), detail
/// inside the opaque mask on all three.
/// The base face: the frame as the 2.5D renderer starts it (the backdrop, the frame's base-face
/// crop pasted), without grain and with kTrialSd over the whole frame, against the recording,
/// detail on the face: inside the crop (its feathered border left out) where the head model's
/// base part projects at the frame's pose. The crop holds the hair and much of the backdrop too
/// (BuildModelOptions::baseMargin), whose little detail measured a third less grain than the skin
/// shows (2.23 -> 1.54 grey levels on GRID s1 when the crop grew to twice the head's width).
void measureBase(const TalkingHead& head, const ModelFrame& f, const cv::Mat& recording, const GrainOptions& o,
                 Sums& sums) {
  if (!head.hasBaseFace()) return;
  const auto crop = head.database().sample(parts::kBase, f.id);
  const auto origin = head.database().sampleOrigin(parts::kBase, f.id);
  if (!crop || !origin) return;
  const cv::Mat rendered = renderBaseFrame(head, f.id);
  if (rendered.size() != recording.size()) return;
  const cv::Mat trial = withGrain(rendered, kTrialSd, static_cast<uint64_t>(f.id));
  const int inset = std::max(3, crop->cols / 16);
  cv::Mat mask = cv::Mat::zeros(recording.size(), CV_8U);
  const cv::Rect inner = cv::Rect(*origin + cv::Point(inset, inset), crop->size() - cv::Size(2 * inset, 2 * inset)) &
                         cv::Rect(0, 0, recording.cols, recording.rows);
  if (inner.area() < 50) return;
  const HeadPart* face = head.head().part(parts::kBase);
  if (!face || face->vertices.empty()) return;
  std::vector<cv::Point> projected;
  for (const auto& v : face->vertices) {
    const glm::dvec2 q = head.camera().project(f.pose.toCamera(v));
    projected.emplace_back(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
  }
  std::vector<cv::Point> hull;
  cv::convexHull(projected, hull);
  cv::fillConvexPoly(mask, hull, cv::Scalar(255));
  cv::Mat inCrop = cv::Mat::zeros(recording.size(), CV_8U);
  inCrop(inner).setTo(255);
  mask &= inCrop;
  if (cv::countNonZero(mask) < 50) return;
  const double dr = pixelDetail(recording, mask, o.detailSigmaPx), dv = pixelDetail(rendered, mask, o.detailSigmaPx),
               dt = pixelDetail(trial, mask, o.detailSigmaPx);
  if (!std::isfinite(dr) || !std::isfinite(dv) || !std::isfinite(dt)) return;
  ++sums.frames, sums.recorded += dr, sums.rendered += dv, sums.trial += dt;
  if (const double c = detailCorrelation(rendered, recording, mask, o.detailSigmaPx); std::isfinite(c))
    sums.texture += c, ++sums.textured;
}

void measureFrame(const TalkingHead& head, const ModelFrame& f, const cv::Mat& recording, const GrainOptions& o,
                  std::map<std::string, Sums>& sums) {
  if (std::find(o.parts.begin(), o.parts.end(), parts::kBase) != o.parts.end())
    measureBase(head, f, recording, o, sums[parts::kBase]);
  for (const ModelPart& p : head.database().parts()) {
    if (std::find(o.parts.begin(), o.parts.end(), p.name) == o.parts.end()) continue;
    const PartOverlay* overlay = p.normalized ? head.overlay(p.name) : nullptr;
    if (!overlay) continue;
    const std::optional<cv::Mat> sample = head.database().sample(p.name, f.id);
    if (!sample) continue;
    const cv::Mat mask = opaqueRegion(*overlay, f.pose, head.camera(), recording.size());
    if (cv::countNonZero(mask) < 50) continue;
    cv::Mat rendered = recording.clone(), trial = recording.clone();
    OverlayBlend plain;  // as the 2.5D renderer draws the part, less the grain
    plain.sharpen = head.sharpen(p.name);
    overlay->draw(rendered, *sample, f.pose, head.camera(), plain);
    OverlayBlend grained = plain;
    grained.grainSd = kTrialSd, grained.grainSeed = static_cast<uint64_t>(f.id);
    overlay->draw(trial, *sample, f.pose, head.camera(), grained);
    const double dr = pixelDetail(recording, mask, o.detailSigmaPx), dv = pixelDetail(rendered, mask, o.detailSigmaPx),
                 dt = pixelDetail(trial, mask, o.detailSigmaPx);
    if (!std::isfinite(dr) || !std::isfinite(dv) || !std::isfinite(dt)) continue;
    Sums& s = sums[p.name];
    ++s.frames, s.recorded += dr, s.rendered += dv, s.trial += dt;
    if (const double c = detailCorrelation(rendered, recording, mask, o.detailSigmaPx); std::isfinite(c))
      s.texture += c, ++s.textured;
    const cv::Scalar a = cv::mean(rendered, mask), b = cv::mean(recording, mask);
    s.blue += (a[0] - a[1]) - (b[0] - b[1]), s.red += (a[2] - a[1]) - (b[2] - b[1]);
  }
}

}  // namespace

GrainReport calibrateGrain(const TalkingHead& head, const Session& session, const GrainOptions& o,
                           ProgressSink& progress) {
  std::string why;
  if (!o.isValid(&why)) throw DataError(why);
  const auto t0 = std::chrono::steady_clock::now();
  GrainReport r;
  const std::vector<const ModelFrame*> frames = pickFrames(head, o);
  std::map<std::string, Sums> sums;
  std::unique_ptr<VideoReader> video;
  std::string open;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (progress.cancelRequested()) {
      r.cancelled = true;
      break;
    }
    progress.report(static_cast<double>(i) / frames.size(), "grain: re-rendering recorded frames");
    const ModelFrame& f = *frames[i];
    try {
      if (open != f.sentence) {
        video.reset(), open = f.sentence;
        const Sentence* s = session.find(f.sentence);
        if (!s) throw DataError("the session has no sentence " + f.sentence);
        video = VideoReader::open(session.resolve(s->video));
      }
      if (!video) continue;
      const cv::Mat recording = video->frame(f.frame);
      if (recording.size() != cv::Size(head.camera().width, head.camera().height))
        throw DataError("its video is " + std::to_string(recording.cols) + "x" + std::to_string(recording.rows) +
                        ", the model's camera " + std::to_string(head.camera().width) + "x" +
                        std::to_string(head.camera().height));
      measureFrame(head, f, recording, o, sums);
    } catch (const Error& e) {
      r.problems.push_back(f.sentence + " frame " + std::to_string(f.frame) + ": " + e.what());
    }
  }
  // Detail adds in quadrature with the grain's: rendered^2 + (sd u)^2, u (detail per grey level
  // of grain, where the renderer puts it) from the trial rendering.
  for (const std::string& part : o.parts) {  // in the order asked for
    const auto found = sums.find(part);
    if (found == sums.end() || found->second.frames == 0) continue;
    if (std::any_of(r.parts.begin(), r.parts.end(), [&](const PartGrain& g) { return g.part == part; })) continue;
    const Sums& s = found->second;
    PartGrain g;
    g.part = part, g.frames = s.frames;
    g.recordedDetail = s.recorded / s.frames, g.renderedDetail = s.rendered / s.frames;
    const double trial = s.trial / s.frames;
    const double lost = g.recordedDetail * g.recordedDetail - g.renderedDetail * g.renderedDetail;
    const double u2 = (trial * trial - g.renderedDetail * g.renderedDetail) / (kTrialSd * kTrialSd);
    g.sd = lost > 0 && u2 > 0 ? std::min(o.maxSd, std::sqrt(lost / u2)) : 0.0;
    if (s.textured > 0) g.textureCorrelation = s.texture / s.textured;
    if (part != parts::kBase) g.blueShift = s.blue / s.frames, g.redShift = s.red / s.frames;
    r.parts.push_back(g);
  }
  progress.report(1.0, "grain: measured");
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

fs::path grainFile(const fs::path& modelDir) { return modelDir / "grain.json"; }

void writeGrain(const fs::path& modelDir, const GrainReport& report) {
  nlohmann::ordered_json j;
  j["format"] = "thead-grain";
  j["version"] = 1;
  nlohmann::ordered_json parts = nlohmann::ordered_json::object();
  for (const PartGrain& p : report.parts)
    parts[p.part] = {{"sd", p.sd},
                     {"recorded_detail", p.recordedDetail},
                     {"rendered_detail", p.renderedDetail},
                     {"frames", p.frames}};
  j["parts"] = parts;
  const fs::path file = grainFile(modelDir), tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw IoError("can't write the grain file", ErrorContext::inFile(tmp));
    out << j.dump(2) << "\n";
    if (!out) throw IoError("can't write the grain file", ErrorContext::inFile(tmp));
  }
  fs::rename(tmp, file);
}

std::map<std::string, double> readGrain(const fs::path& modelDir) {
  std::map<std::string, double> out;
  const fs::path file = grainFile(modelDir);
  if (!fs::exists(file)) return out;
  std::ifstream in(file);
  if (!in) throw IoError("can't read the grain file", ErrorContext::inFile(file));
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    if (!jsonFormatIs(j, "thead-grain")) throw DataError("not a grain file (format is not \"thead-grain\")");
    for (const auto& [part, v] : j.at("parts").items()) {
      const double sd = v.at("sd").get<double>();
      if (!(sd >= 0) || sd > 64) throw DataError("the grain of " + part + " must be 0..64 grey levels");
      out[part] = sd;
    }
  } catch (const nlohmann::json::exception& e) {
    throw DataError(std::string("the grain file is not valid: ") + e.what(), ErrorContext::inFile(file));
  } catch (const DataError& e) {
    throw DataError(e.message(), ErrorContext::inFile(file));
  }
  return out;
}

}  // namespace thead::core
