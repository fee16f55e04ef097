#include "thead/analysis/SessionAnalysis.h"

#include <atomic>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <opencv2/core.hpp>

#include "thead/media/VideoReader.h"

namespace thead::core {

namespace {

/// One pass over the video's frames, each multiplied by gains (B, G, R) first unless they are 1.
FaceTrack analysePass(VideoReader& reader, const FaceModel& model, const CameraIntrinsics& camera, glm::dvec3 gains,
                      int64_t& ns) {
  FaceTrack track;
  track.pointNames = analysisPointNames();
  track.colourGains = gains;
  const bool balance = gains != glm::dvec3(1.0);
  FaceFrame prev;
  const double fps = reader.info().rate.perSecond();
  cv::Mat balanced;
  for (int64_t k = 0; k < reader.frameCount(); ++k) {
    cv::Mat img = reader.frame(k);
    auto t0 = std::chrono::steady_clock::now();
    if (balance) {
      cv::multiply(img, cv::Scalar(gains.x, gains.y, gains.z), balanced);
      img = balanced;
    }
    FaceFrame f = analyzeFrame(img, model, camera, prev.found ? &prev : nullptr);
    ns += std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count();
    f.frame = k;
    f.time = k / fps;
    if (f.found) prev = f;
    track.frames.push_back(std::move(f));
  }
  return track;
}

}  // namespace

int64_t framesWithMouth(const FaceTrack& t) {
  int64_t n = 0;
  for (const auto& f : t.frames) n += f.found && !(f.flags & face_flags::kMouthLost);
  return n;
}

glm::dvec3 whiteBalanceGains(const FaceTrack& track, const FaceModel& model) {
  const glm::dvec3 one(1.0);
  if (std::isnan(model.skinReferenceBgr.x)) return one;
  std::array<std::vector<double>, 3> ch;
  for (const auto& f : track.frames)
    if (f.found && !std::isnan(f.skinBgr.x))
      for (int k = 0; k < 3; ++k) ch[k].push_back(f.skinBgr[k] / track.colourGains[k]);  // as recorded
  if (ch[0].size() < 5) return one;
  glm::dvec3 g;
  for (int k = 0; k < 3; ++k) {
    std::nth_element(ch[k].begin(), ch[k].begin() + ch[k].size() / 2, ch[k].end());
    const double recorded = ch[k][ch[k].size() / 2];
    g[k] = recorded > 8 ? std::clamp(model.skinReferenceBgr[k] / recorded, 0.5, 2.0) : 1.0;
  }
  return g;
}

FaceTrack analyzeVideo(const std::filesystem::path& video, const FaceModel& model, const CameraIntrinsics& camera, double* seconds) {
  auto reader = VideoReader::open(video);
  int64_t ns = 0;
  FaceTrack track = analysePass(*reader, model, camera, glm::dvec3(1.0), ns);
  // A sentence lit otherwise than the training frames (another day, warmer light) moves the
  // colours out of their classes: white-balance its frames to the training skin and analyse
  // them again, keeping the pass that finds more frames with their mouth.
  const glm::dvec3 g = whiteBalanceGains(track, model);
  const double off = std::max({std::abs(std::log(g.x)), std::abs(std::log(g.y)), std::abs(std::log(g.z))});
  if (off > kWhiteBalanceTolerance) {
    FaceTrack balanced = analysePass(*reader, model, camera, g, ns);
    if (framesWithMouth(balanced) > framesWithMouth(track)) track = std::move(balanced);
  }
  filterTrack(track, model, camera);
  if (seconds) *seconds = ns * 1e-9;
  return track;
}

SessionAnalysisReport analyzeSession(Session& session, const FaceModel& model, const CameraIntrinsics& camera,
                                     const BatchOptions& options, ProgressSink& progress,
                                     const std::function<void(const BatchFailure&)>& onFailure) {
  std::atomic<int64_t> frames{0}, found{0}, ns{0}, withMouth{0}, balanced{0};
  const auto root = session.root();
  std::filesystem::create_directories(root / "analysis");
  auto work = [&](Sentence& s) -> StepOutcome {
    double seconds = 0;
    FaceTrack track = analyzeVideo(root / s.video, model, camera, &seconds);
    ns += static_cast<int64_t>(seconds * 1e9);
    int64_t ok = 0;
    for (const auto& f : track.frames) ok += f.found;
    withMouth += framesWithMouth(track);
    const bool wb = track.colourGains != glm::dvec3(1.0);
    balanced += wb;
    writeFaceTrackCsv(track, root / "analysis" / (s.id + ".csv"));
    frames += static_cast<int64_t>(track.frames.size());
    found += ok;
    char gains[96] = "";
    if (wb) std::snprintf(gains, sizeof gains, " (white-balanced: gains B %.2f G %.2f R %.2f)", track.colourGains.x, track.colourGains.y, track.colourGains.z);
    return StepOutcome::success(std::to_string(ok) + " of " + std::to_string(track.frames.size()) + " frames found" + gains);
  };
  SessionAnalysisReport r;
  r.batch = runBatch(session, "analyze", work, options, progress, onFailure);
  r.frames = frames.load();
  r.found = found.load();
  r.foundWithMouth = withMouth.load();
  r.whiteBalanced = balanced.load();
  r.secondsAnalysing = ns.load() * 1e-9;
  return r;
}

}  // namespace thead::core
