#include "thead/analysis/SessionAnalysis.h"

#include <atomic>
#include <chrono>

#include "thead/media/VideoReader.h"

namespace thead::core {

FaceTrack analyzeVideo(const std::filesystem::path& video, const FaceModel& model, const CameraIntrinsics& camera, double* seconds) {
  auto reader = VideoReader::open(video);
  FaceTrack track;
  track.pointNames = analysisPointNames();
  FaceFrame prev;
  const double fps = reader->info().rate.perSecond();
  int64_t ns = 0;
  for (int64_t k = 0; k < reader->frameCount(); ++k) {
    cv::Mat img = reader->frame(k);
    auto t0 = std::chrono::steady_clock::now();
    FaceFrame f = analyzeFrame(img, model, camera, prev.found ? &prev : nullptr);
    ns += std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count();
    f.frame = k;
    f.time = k / fps;
    if (f.found) prev = f;
    track.frames.push_back(std::move(f));
  }
  filterTrack(track, model, camera);
  if (seconds) *seconds = ns * 1e-9;
  return track;
}

SessionAnalysisReport analyzeSession(Session& session, const FaceModel& model, const CameraIntrinsics& camera,
                                     const BatchOptions& options, ProgressSink& progress,
                                     const std::function<void(const BatchFailure&)>& onFailure) {
  std::atomic<int64_t> frames{0}, found{0}, ns{0};
  const auto root = session.root();
  std::filesystem::create_directories(root / "analysis");
  auto work = [&](Sentence& s) -> StepOutcome {
    double seconds = 0;
    FaceTrack track = analyzeVideo(root / s.video, model, camera, &seconds);
    ns += static_cast<int64_t>(seconds * 1e9);
    int64_t ok = 0;
    for (const auto& f : track.frames) ok += f.found;
    writeFaceTrackCsv(track, root / "analysis" / (s.id + ".csv"));
    frames += static_cast<int64_t>(track.frames.size());
    found += ok;
    return StepOutcome::success(std::to_string(ok) + " of " + std::to_string(track.frames.size()) + " frames found");
  };
  SessionAnalysisReport r;
  r.batch = runBatch(session, "analyze", work, options, progress, onFailure);
  r.frames = frames.load();
  r.found = found.load();
  r.secondsAnalysing = ns.load() * 1e-9;
  return r;
}

}  // namespace thead::core
