#pragma once
// `thead analyze`: every sentence of a session analysed frame by frame through the batch
// runner (parallel, resumable, failures reported); per sentence analysis/ID.csv (FaceTrack.h).

#include "thead/analysis/FaceAnalysis.h"
#include "thead/session/BatchRunner.h"

namespace thead::core {

struct SessionAnalysisReport {
  BatchReport batch;
  int64_t frames = 0, found = 0;
  double secondsAnalysing = 0;  ///< summed over jobs, decoding excluded
};

/// Analyses one video frame by frame (tracking from the last found frame) and filters the
/// track over time; seconds, if given, receives the time spent analysing (decoding excluded).
/// Throws IoError / DataError for an unreadable video.
FaceTrack analyzeVideo(const std::filesystem::path& video, const FaceModel& model, const CameraIntrinsics& camera, double* seconds = nullptr);

/// Analyses the session's sentences with a trained face model and the session's camera.
SessionAnalysisReport analyzeSession(Session& session, const FaceModel& model, const CameraIntrinsics& camera,
                                     const BatchOptions& options, ProgressSink& progress,
                                     const std::function<void(const BatchFailure&)>& onFailure = {});

}  // namespace thead::core
