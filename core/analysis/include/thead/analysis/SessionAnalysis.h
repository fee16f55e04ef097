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
/// (FaceFrame::skinBgr, as recorded: each frame's own gains divided out) to the model's
/// skinReferenceBgr; 1 where either is unknown or fewer than 5 frames measured it. Each gain
/// is kept within 0.5..2. first/count: only those frames (count 0: to the end).
glm::dvec3 whiteBalanceGains(const FaceTrack& track, const FaceModel& model, size_t first = 0, size_t count = 0);

/// The colours re-trained within a sentence (thesis §2.6.2: "every 20-50 frames"): the white
/// balance is measured over blocks of this many frames, and each frame's gains interpolated
/// between its block's and the next one's, so the classes follow light that changes during a
/// sentence. A block with fewer than 5 frames measured takes the sentence's gains.
inline constexpr int kColourBlockFrames = 30;

/// Per-frame gains for a track (see kColourBlockFrames): the gains of each block of
/// blockFrames frames (whiteBalanceGains over the block, the whole track's where the block has
/// too few measured frames), interpolated linearly in log gain between block centres.
std::vector<glm::dvec3> blockWhiteBalance(const FaceTrack& track, const FaceModel& model, int blockFrames = kColourBlockFrames);

/// Analyses one video frame by frame (tracking from the last found frame) and filters the
/// track over time; seconds, if given, receives the time spent analysing (decoding excluded).
/// Where the sentence's skin, or a block of kColourBlockFrames of it, is coloured otherwise
/// than in the training frames (by more than kWhiteBalanceTolerance), the frames are
/// white-balanced to it (von Kries gains from the cheeks, per block: blockWhiteBalance) and
/// analysed again, the pass that finds more frames with their mouth kept (FaceTrack::colourGains
/// and FaceFrame::colourGains say which).
/// Throws IoError / DataError for an unreadable video.
FaceTrack analyzeVideo(const std::filesystem::path& video, const FaceModel& model, const CameraIntrinsics& camera, double* seconds = nullptr);

/// Kernels cut from the recording (thesis §2.6.2, Fig. 2.23): the marked frames' kernels see a
/// mouth corner or an eye corner as it looked there; a mouth opened wider or an eye half closed
/// looks otherwise. addRecordedKernels analyses some of the session's sentences, sorts the
/// frames by the shape of each feature -- a grid of mouth widths x heights per mouth corner (the
/// thesis's nine; equal counts per bin), optionally of lid gaps per eye corner (its three) --
/// and cuts one more kernel per grid node. A frame's point is where a kernel the model already
/// holds matched it best (as exact as correlation makes it, not the colour analysis's guess);
/// nodes are filled best match first, each new kernel then matching the frames of the others,
/// so the grid grows from the marked shapes out to the extremes. A node's kernel is the average
/// of its `averaged` matched frames nearest its median shape, each shifted sub-pixel onto the
/// same point, so that no single frame's match error stays in it as a bias. The thesis let the
/// technician pick among candidates; this picks automatically. In analysis a mouth corner tries
/// the marked kernels and the recorded one of the nearest shape (FaceAnalysis.h, analyzeFrame).
/// GRID s1: the mouth width's frame-to-frame jitter 90th/99th percentile 0.71/4.3 -> 0.52/1.3 px.
struct RecordedKernelOptions {
  int sentences = 8;          ///< sentences analysed for the examples, spread over the session
  int mouthWidths = 3;        ///< grid of each mouth corner: widths ...
  int mouthHeights = 3;       ///< ... times heights (inner lip gap)
  /// Grid of each eye corner: lid gaps (the thesis: three). 0, the default, cuts none: the eye
  /// corners' kernels lie beside the corner (FaceModel::kernelRect), where the lids' opening
  /// changes little, and more kernels there only add choices that fit the noise -- on the
  /// virtual talent three per corner took the pose error from 0.36 to 0.74 degrees; on GRID s1
  /// they found 0.07% more frames and raised the pose jitter's 90th percentile 0.30 -> 0.33.
  /// (A 0 for either mouth axis cuts no mouth kernels.)
  int eyeOpenings = 0;
  /// A frame is cut only where a kernel already held matched its point at least this well
  /// (normalized cross-correlation).
  double minNcc = 0.85;
  int candidatesPerNode = 40;  ///< frames of a node tried (spread over the node's frames)
  int averaged = 8;            ///< frames of a node averaged into its kernel

  bool isValid(std::string* why = nullptr) const;
};

struct RecordedKernelReport {
  int64_t frames = 0;        ///< frames analysed
  int mouthKernels = 0;      ///< kernels added for the two mouth corners (at most 2 x widths x heights)
  int eyeKernels = 0;        ///< kernels added for the four eye corners (at most 4 x openings)
  int emptyNodes = 0;        ///< grid nodes no analysed frame fell in
  int unmatchedNodes = 0;    ///< nodes whose frames no kernel matched at minNcc
  bool cancelled = false;
};

/// Adds to `model` kernels cut from the session's recording (see RecordedKernelOptions). Reads
/// the videos of options.sentences sentences spread over the session. Throws DataError for
/// invalid options, IoError / DataError for an unreadable video.
RecordedKernelReport addRecordedKernels(FaceModel& model, const Session& session, const CameraIntrinsics& camera,
                                        const RecordedKernelOptions& options, ProgressSink& progress);

/// The face model a session is analysed with (what `thead analyze` uses): the training file's
/// colour regions and marked frames read from the session (AnalysisTraining::sampleRegions),
/// FaceModel::train, then addRecordedKernels; report (may be null) receives what the latter
/// did. Throws as those do.
FaceModel trainSessionFaceModel(const Session& session, AnalysisTraining training, const std::vector<glm::dvec3>& posePoints,
                                const CameraIntrinsics& camera, const RecordedKernelOptions& kernels, ProgressSink& progress,
                                RecordedKernelReport* report = nullptr);

/// Analyses the session's sentences with a trained face model and the session's camera.
SessionAnalysisReport analyzeSession(Session& session, const FaceModel& model, const CameraIntrinsics& camera,
                                     const BatchOptions& options, ProgressSink& progress,
                                     const std::function<void(const BatchFailure&)>& onFailure = {});

}  // namespace thead::core
