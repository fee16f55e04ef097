#pragma once
// `thead analyze`: every sentence of a session analysed frame by frame through the batch
// runner (parallel, resumable, failures reported); per sentence analysis/ID.csv (FaceTrack.h).

#include "thead/analysis/FaceAnalysis.h"
#include "thead/session/BatchRunner.h"

namespace thead::core {

struct SessionAnalysisReport {
  BatchReport batch;
  int64_t frames = 0, found = 0;
  int64_t foundWithMouth = 0;     ///< found frames whose lips were found too (no kMouthLost)
  int64_t whiteBalanced = 0;      ///< sentences analysed white-balanced (FaceTrack::colourGains)
  double secondsAnalysing = 0;  ///< summed over jobs, decoding excluded
};

/// Frames of a track found with their lips too (found, no kMouthLost).
int64_t framesWithMouth(const FaceTrack& track);

/// A sentence's colour cast against the training frames larger than this (|ln gain| of a
/// channel; 0.04 = 4%) has its frames white-balanced and analysed again.
inline constexpr double kWhiteBalanceTolerance = 0.04;

/// The per-channel gains (B, G, R) that bring the median skin colour of a track's found frames
/// (FaceFrame::skinBgr, as recorded: the track's own gains divided out) to the model's
/// skinReferenceBgr; 1 where either is unknown or fewer than 5 frames measured it. Each gain
/// is kept within 0.5..2.
glm::dvec3 whiteBalanceGains(const FaceTrack& track, const FaceModel& model);

/// Analyses one video frame by frame (tracking from the last found frame) and filters the
/// track over time; seconds, if given, receives the time spent analysing (decoding excluded).
/// Where the sentence's skin is coloured otherwise than in the training frames (by more than
/// kWhiteBalanceTolerance), the frames are white-balanced to it (von Kries gains from the
/// cheeks, whiteBalanceGains) and analysed again, the pass that finds more frames with their
/// mouth kept (FaceTrack::colourGains says which).
/// Throws IoError / DataError for an unreadable video.
FaceTrack analyzeVideo(const std::filesystem::path& video, const FaceModel& model, const CameraIntrinsics& camera, double* seconds = nullptr);

/// Analyses the session's sentences with a trained face model and the session's camera.
SessionAnalysisReport analyzeSession(Session& session, const FaceModel& model, const CameraIntrinsics& camera,
                                     const BatchOptions& options, ProgressSink& progress,
                                     const std::function<void(const BatchFailure&)>& onFailure = {});

}  // namespace thead::core
