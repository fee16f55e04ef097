#pragma once
// `thead analyze`: every sentence of a session analysed frame by frame through the batch
// runner (parallel, resumable, failures reported); per sentence analysis/ID.csv (FaceTrack.h).

#include "thead/analysis/FaceAnalysis.h"
#include "thead/session/BatchRunner.h"

namespace thead::core {

struct SessionAnalysisReport {
  BatchReport batch;
  int64_t frames = 0, found = 0;
  int64_t foundWithMouth = 0;   ///< found frames whose lips were found too (no kMouthLost)
  int64_t whiteBalanced = 0;    ///< sentences analysed white-balanced (FaceTrack::colourGains)
  double secondsAnalysing = 0;  ///< summed over jobs, decoding excluded
};

/// The camera a session was filmed with (what every step over the session uses).
struct SessionCamera {
  CameraIntrinsics camera;
  bool assumed = false;  ///< no calibration file: CameraIntrinsics::talentDefault was assumed
  std::string note;      ///< what was assumed and why, for the user; empty when calibrated
};

/// The session's calibration file (Session::calibration) where it names one that exists, else
/// CameraIntrinsics::talentDefault (a 26-degree field of view) at the size of its first video,
/// said in the note. Throws DataError for a session without sentences or a malformed
/// calibration, IoError / DataError when the first video can't be read.
SessionCamera sessionCamera(const Session& session);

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
std::vector<glm::dvec3> blockWhiteBalance(const FaceTrack& track, const FaceModel& model,
                                          int blockFrames = kColourBlockFrames);

struct VideoAnalysisOptions {
  /// Re-analyse white-balanced where the sentence's skin, or a block of colourBlockFrames of
  /// it, is coloured otherwise than in the training frames by more than this (|ln gain| of a
  /// channel; 0.04 = 4%); 0 balances every sentence, a negative value none.
  double whiteBalanceTolerance = kWhiteBalanceTolerance;
  int colourBlockFrames = kColourBlockFrames;  ///< frames a colour block spans (blockWhiteBalance)
  int filterHalfWidth = 2;                     ///< the track's temporal filter (filterTrack), frames a side; 0: none
  bool isValid(std::string* why = nullptr) const;
};

struct VideoAnalysisResult {
  FaceTrack track;
  int64_t found = 0;            ///< frames whose face was found
  int64_t foundWithMouth = 0;   ///< ... with their lips too (framesWithMouth)
  bool whiteBalanced = false;   ///< the white-balanced pass was kept (FaceTrack::colourGains)
  double secondsAnalysing = 0;  ///< decoding excluded
};

/// Analyses one video frame by frame (tracking from the last found frame) and filters the
/// track over time. Where the sentence's skin, or a block of it, is coloured otherwise than in
/// the training frames (VideoAnalysisOptions::whiteBalanceTolerance), the frames are
/// white-balanced to it (von Kries gains from the cheeks, per block: blockWhiteBalance) and
/// analysed again, the pass that finds more frames with their mouth kept (FaceTrack::colourGains
/// and FaceFrame::colourGains say which). Throws DataError for invalid options, IoError /
/// DataError for an unreadable video.
VideoAnalysisResult analyzeVideo(const std::filesystem::path& video, const FaceModel& model,
                                 const CameraIntrinsics& camera, const VideoAnalysisOptions& options = {});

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
struct RecordedKernelOptions {
  int sentences = 8;     ///< sentences analysed for the examples, spread over the session
  int mouthWidths = 3;   ///< grid of each mouth corner: widths ...
  int mouthHeights = 3;  ///< ... times heights (inner lip gap)
  /// Grid of each eye corner: lid gaps (the thesis: three). 0, the default, cuts none: the eye
  /// corners' kernels lie beside the corner (FaceModel::kernelRect), where the lids' opening
  /// changes little, and more kernels there only add choices that fit the noise (measured in
  /// docs/analysis.md). A 0 for either mouth axis cuts no mouth kernels.
  int eyeOpenings = 0;
  /// A frame is cut only where a kernel already held matched its point at least this well
  /// (normalized cross-correlation).
  double minNcc = 0.85;
  int candidatesPerNode = 40;  ///< frames of a node tried (spread over the node's frames)
  int averaged = 8;            ///< frames of a node averaged into its kernel

  bool isValid(std::string* why = nullptr) const;
};

struct RecordedKernelReport {
  int64_t frames = 0;      ///< frames analysed
  int mouthKernels = 0;    ///< kernels added for the two mouth corners (at most 2 x widths x heights)
  int eyeKernels = 0;      ///< kernels added for the four eye corners (at most 4 x openings)
  int emptyNodes = 0;      ///< grid nodes no analysed frame fell in
  int unmatchedNodes = 0;  ///< nodes whose frames no kernel matched at minNcc
  bool cancelled = false;
};

/// Adds to `model` kernels cut from the session's recording (see RecordedKernelOptions). Reads
/// the videos of options.sentences sentences spread over the session. Throws DataError for
/// invalid options, IoError / DataError for an unreadable video.
RecordedKernelReport addRecordedKernels(FaceModel& model, const Session& session, const CameraIntrinsics& camera,
                                        const RecordedKernelOptions& options, ProgressSink& progress);

/// What a session's face model is learned from.
struct FaceModelInputs {
  const Session& session;
  AnalysisTraining training;           ///< the marked frames and colour samples (regions read here)
  std::vector<glm::dvec3> posePoints;  ///< the head model's pose points (poseFeatures()), mm
  CameraIntrinsics camera;             ///< the session's camera
};

struct SessionFaceModel {
  FaceModel model;
  RecordedKernelReport kernels;  ///< what addRecordedKernels did
};

/// The face model a session is analysed with (what `thead analyze` uses): the training file's
/// colour regions and marked frames read from the session (AnalysisTraining::sampleRegions),
/// FaceModel::train, then addRecordedKernels. Throws as those do.
SessionFaceModel trainSessionFaceModel(const FaceModelInputs& inputs, const RecordedKernelOptions& kernels,
                                       ProgressSink& progress);

/// Analyses the session's sentences with a trained face model and the session's camera.
SessionAnalysisReport analyzeSession(Session& session, const FaceModel& model, const CameraIntrinsics& camera,
                                     const BatchOptions& options, ProgressSink& progress,
                                     const std::function<void(const BatchFailure&)>& onFailure = {});

}  // namespace thead::core
