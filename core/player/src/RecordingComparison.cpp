// A recorded sentence against its synthesis with itself left out: the frames of both, the
// recording's sound from the session, and the side-by-side video of the two.
#include <chrono>
#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

#include "thead/base/Error.h"
#include "thead/media/VideoWriter.h"
#include "thead/player/Preview.h"
#include "thead/session/Session.h"

namespace thead::core {

namespace fs = std::filesystem;

namespace {

constexpr int kSoundRate = 44100;  // Hz of the comparison's sound (mono): what players expect
constexpr int kCaptionPx = 22;     // height of the caption band over the side-by-side pictures

/// The sentence's recorded sound, 1/fps of it for each of its frames from the frame's recording
/// time (so a frame discarded from the model takes its sound with it and the rest stays in sync),
/// from the session the model was built from -- where the build recorded it, else a folder of the
/// same name beside the model; empty (note says why) when it is in neither.
AudioBuffer recordedSound(const TalkingHead& head, const std::string& id, const std::vector<double>& frameTimes,
                          double fps, std::string& note) {
  const fs::path recorded = head.database().sessionDir();
  if (recorded.empty()) {
    note = "no sound: the model does not name its session";
    return {};
  }
  // Where the build left it, else beside the model under the same name (the two moved together).
  std::error_code ec;
  fs::path dir = recorded;
  if (!fs::exists(dir / Session::kManifestName, ec))
    dir = fs::absolute(head.database().dir(), ec).parent_path() / recorded.filename();
  if (!fs::exists(dir / Session::kManifestName, ec)) {
    note = "no sound: the session the model was built from is no longer at " + recorded.string() +
           " (nor beside the model)";
    return {};
  }
  try {
    const Session session = Session::open(dir);
    const Sentence* s = session.find(id);
    if (!s) {
      note = "no sound: the session at " + dir.string() + " has no sentence " + id;
      return {};
    }
    AudioDecodeOptions o;
    o.sampleRate = kSoundRate;
    const fs::path file = session.resolve(s->audio.empty() ? s->video : s->audio);
    const AudioBuffer all = decodeAudio(file, o);
    AudioBuffer out;
    out.sampleRate = kSoundRate;
    const double offset = session.avOffsetOf(*s).count();
    const size_t n = static_cast<size_t>(std::lround(frameTimes.size() / fps * kSoundRate));
    out.samples.assign(n, 0.0f);  // silence where the recording has no sound
    for (size_t f = 0; f < frameTimes.size(); ++f) {
      const int64_t to0 = std::lround(f / fps * kSoundRate), to1 = std::lround((f + 1) / fps * kSoundRate);
      const int64_t from = all.sampleAt(Seconds(frameTimes[f] - offset));
      for (int64_t k = 0; to0 + k < to1 && to0 + k < static_cast<int64_t>(n); ++k)
        if (from + k >= 0 && from + k < all.frameCount()) out.samples[to0 + k] = all.samples[from + k];
    }
    note = "sound from " + file.string();
    return out;
  } catch (const Error& e) {
    note = std::string("no sound: ") + e.what();
    return {};
  }
}

/// One picture of the pair with its caption above it.
void drawCaptioned(cv::Mat& canvas, const cv::Mat& picture, int x, const std::string& caption) {
  const cv::Size size(std::min(picture.cols, canvas.cols - x), std::min(picture.rows, canvas.rows - kCaptionPx));
  picture(cv::Rect({0, 0}, size)).copyTo(canvas(cv::Rect({x, kCaptionPx}, size)));
  cv::putText(canvas, caption, {x + 6, kCaptionPx - 6}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(235, 235, 235), 1,
              cv::LINE_AA);
}

}  // namespace

std::string RecordingComparison::summary() const {
  const LeaveOneOutResult& e = evaluation;
  char b[300];
  std::snprintf(b, sizeof b,
                "%s, left out: mouth opening correlates %.3f with the recording, RMS %.2f mm, closures %d of %d",
                e.sentence.c_str(), e.correlation, e.rmsMm, e.closuresHit, e.closures);
  return b;
}

RecordingComparison compareWithRecording(const TalkingHead& head, const std::string& sentence,
                                         const SelectionOptions& options) {
  if (!head.hasBaseFace())
    throw DataError("comparing with a recording needs the model's base-face crops (built without --no-base-face)");
  return compareWithRecording(head, leaveOneOut(head.selection(), sentence, options));
}

RecordingComparison compareWithRecording(const TalkingHead& head, LeaveOneOutResult evaluation) {
  if (!head.hasBaseFace())
    throw DataError("comparing with a recording needs the model's base-face crops (built without --no-base-face)");
  if (!evaluation.recordedIds.empty() && !head.hasBaseCrop(head.frame(evaluation.recordedIds.front())))
    throw DataError("sentence \"" + evaluation.sentence +
                    "\" has no base-face crops (the build keeps them for --base-minutes of the recordings): "
                    "compare a sentence that has them");
  RecordingComparison c;
  c.fps = head.selection().fps;
  c.evaluation = std::move(evaluation);
  const LeaveOneOutResult& e = c.evaluation;
  for (size_t i = 0; i < e.recordedIds.size(); ++i) {
    PlayerFrame rec;
    rec.mouth = rec.base = e.recordedIds[i];
    PlayerFrame syn = rec;
    syn.mouth = i < e.chosenIds.size() ? e.chosenIds[i] : rec.mouth;
    c.recorded.push_back(rec), c.synthesized.push_back(syn);
  }
  std::vector<double> times;
  for (int64_t id : e.recordedIds) times.push_back(head.frame(id).time);
  if (!times.empty()) c.sound = recordedSound(head, e.sentence, times, c.fps, c.soundNote);
  return c;
}

ComparisonVideoReport writeComparisonVideo(const TalkingHead& head, const RecordingComparison& comparison,
                                           const fs::path& out, ProgressSink& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  ComparisonVideoReport rep;
  rep.fps = comparison.fps;
  rep.withSound = !comparison.sound.samples.empty();
  const CameraIntrinsics& cam = head.camera();
  const int w = cam.width / 2 * 2, h = (cam.height + kCaptionPx) / 2 * 2;
  VideoWriterOptions vo;
  vo.rate = FrameRate::fromPerSecond(comparison.fps);
  if (out.has_parent_path()) fs::create_directories(out.parent_path());
  VideoWriter video(out, 2 * w, h, vo, rep.withSound ? &comparison.sound : nullptr);
  const auto renderer = makeHeadRenderer(head, HeadRendererKind::TwoAndHalfD);
  const size_t n = comparison.recorded.size();
  for (size_t i = 0; i < n; ++i) {
    if (progress.cancelRequested()) {
      rep.cancelled = true;
      return rep;  // the writer, unfinished, removes its temporary file
    }
    cv::Mat canvas(h, 2 * w, CV_8UC3, cv::Scalar(24, 24, 24));
    drawCaptioned(canvas, renderer->render(comparison.recorded[i]), 0, "recording " + comparison.evaluation.sentence);
    drawCaptioned(canvas, renderer->render(comparison.synthesized[i]), w, "synthesis, left out");
    video.write(canvas);
    ++rep.frames;
    progress.report(static_cast<double>(i + 1) / n, "writing the side-by-side video");
  }
  video.finish();
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace thead::core
