#include "thead/player/Preview.h"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "thead/base/Error.h"

namespace thead::core {

std::string PreviewResult::summary() const {
  char b[300];
  std::snprintf(b, sizeof b, "%zu frames at %.0f fps (%.2f s), %zu segments, closures %d of %d made; planned in %.2f s",
                frames.size(), plan.fps, frames.empty() ? 0.0 : frames.size() / plan.fps, segments.size(),
                closures - missedClosures, closures, seconds);
  return b;
}

int frameAtTime(double fps, int frameCount, double seconds) {
  if (frameCount <= 0 || !(fps > 0)) return -1;
  if (!(seconds > 0)) return 0;
  return static_cast<int>(std::min<double>(frameCount - 1, std::floor(seconds * fps + 1e-9)));
}

namespace {

/// The context-mean opening (mm) of the target at the recorded rate: the trajectory the search
/// is pulled towards (SelectionOptions::trajectoryWeight) and the evaluation's reference.
std::vector<float> targetTrajectory(const SelectionDatabase& db, const LabelTimeline& timeline) {
  const std::vector<Phoneme> target = targetPhonemes(timeline, db.fps);
  std::vector<uint8_t> ph(target.size());
  for (size_t i = 0; i < target.size(); ++i) ph[i] = static_cast<uint8_t>(index(target[i]));
  std::vector<std::array<uint32_t, 3>> keys;
  contextKeys(ph.data(), ph.size(), keys);
  std::vector<float> out(keys.size());
  for (size_t i = 0; i < keys.size(); ++i) out[i] = db.meanOpening(keys[i]);
  return out;
}

/// Segments of the search path: steps that follow each other in one recording.
std::vector<int> pathSegments(const SelectionResult& s) {
  std::vector<int> seg(s.path.size(), 0);
  for (size_t i = 1; i < s.path.size(); ++i) {
    const bool next = s.path[i].sequence == s.path[i - 1].sequence && s.path[i].frame == s.path[i - 1].frame + 1;
    seg[i] = seg[i - 1] + (next ? 0 : 1);
  }
  return seg;
}

}  // namespace

PreviewResult planPreview(const TalkingHead& head, const SpeechInput& input, const SynthesisOptions& options,
                          ProgressSink* progress) {
  const auto t0 = std::chrono::steady_clock::now();
  PreviewResult r;
  r.plan = planAnimation(head, input, options, progress);
  if (r.plan.cancelled) {
    r.cancelled = true;
    return r;
  }
  const AnimationPlan& p = r.plan;
  const std::vector<float> trajectory = targetTrajectory(head.selection(), p.timeline);
  const std::vector<int> pathSegment = pathSegments(p.selection);
  const double recordedFps = head.selection().fps;
  auto opening = [&](int64_t id) { return id >= 0 ? head.frame(id).openingMm : NAN; };
  int lastPathSegment = -1;
  std::vector<int> shownAs(pathSegment.empty() ? 0 : pathSegment.back() + 1, -1);  // output segment of a path segment
  for (size_t i = 0; i < p.frames.size(); ++i) {
    const PlayerFrame& pf = p.frames[i];
    PreviewFrame f;
    f.timeS = static_cast<double>(i) / p.fps;
    f.mouth = pf.mouth, f.mouthBlend = pf.mouthBlend, f.blend = pf.blend;
    if (pf.mouth >= 0) {
      const ModelFrame& m = head.frame(pf.mouth);
      f.sentence = m.sentence, f.recordedFrame = m.frame;
    }
    f.openingMm = opening(pf.mouth);
    if (pf.mouthBlend >= 0 && pf.blend > 0)
      f.openingMm = (1 - pf.blend) * f.openingMm + pf.blend * opening(pf.mouthBlend);
    const size_t k = static_cast<size_t>(std::floor(f.timeS * recordedFps + 1e-9));
    if (k < trajectory.size()) f.targetOpeningMm = trajectory[k];
    if (k < p.selection.trajectory.size()) f.searchTargetMm = p.selection.trajectory[k];
    const int step = i < p.script.size() ? p.script[i].step : -1;
    if (step >= 0 && step < static_cast<int>(p.selection.path.size())) {
      const SelectedFrame& s = p.selection.path[step];
      f.target = s.target, f.targetCost = s.targetCost, f.concatCost = s.concatCost;
      if (pathSegment[step] != lastPathSegment) {
        lastPathSegment = pathSegment[step];
        PreviewSegment seg;
        seg.sentence = f.sentence, seg.firstRecordedFrame = seg.lastRecordedFrame = f.recordedFrame;
        seg.firstFrame = static_cast<int>(i);
        r.segments.push_back(seg);
        shownAs[lastPathSegment] = static_cast<int>(r.segments.size()) - 1;
      }
      PreviewSegment& seg = r.segments.back();
      seg.lastFrame = static_cast<int>(i), seg.lastRecordedFrame = f.recordedFrame;
      f.segment = static_cast<int>(r.segments.size()) - 1;
    }
    r.frames.push_back(std::move(f));
  }
  // Costs per segment over its search steps (each step once, however many output frames show it).
  for (size_t s = 0; s < p.selection.path.size(); ++s) {
    const int seg = shownAs[pathSegment[s]];
    if (seg < 0) continue;  // a segment no output frame shows (output slower than the recording)
    r.segments[seg].targetCost += p.selection.path[s].targetCost;
    r.segments[seg].concatCost += p.selection.path[s].concatCost;
  }
  r.closures = p.selection.closureWindows;
  r.missedClosures = static_cast<int>(p.selection.missedClosures.size());
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace thead::core
