#pragma once
// `thead build-db`: from an analysed, labelled session to a model folder (ModelDatabase.h).
// Every sentence with an analysis (analysis/ID.csv) and phoneme labels is read frame by frame;
// each found frame's mouth and eye parts are normalized (PartNormalizer.h), the base face cropped
// for the 2.5D renderer, all compressed (SampleCodec.h) and their features computed; then PCA,
// the feature weights, the viseme distance matrix and the lookup table are computed and the
// catalog written. Sentences are extracted by parallel jobs into MODEL/.build/ (one file each,
// written atomically), so an interrupted build resumes where it stopped; a sentence that fails
// is reported and left out.

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "thead/base/Progress.h"
#include "thead/geometry/Camera.h"
#include "thead/media/SampleCodec.h"
#include "thead/model/HeadModel.h"
#include "thead/model/MaskContours.h"
#include "thead/samples/PartNormalizer.h"
#include "thead/session/BatchRunner.h"
#include "thead/session/Session.h"

namespace thead::core {

struct BuildModelOptions {
  int jobs = 0;       ///< parallel extraction jobs; 0 = one per core
  bool redo = false;  ///< extract again sentences extracted by an earlier run
  /// Compression of the mouth samples (x265's slow preset: 0.3 dB more at the same size).
  SampleCodecOptions codec{SampleCodecKind::Hevc, 27, "slow", 0, true};
  /// Compression of the eye samples: finer detail (iris, lashes) in few pixels, so a lower crf,
  /// and a key every 20 (their denser streams decode slower).
  SampleCodecOptions eyeCodec{SampleCodecKind::Hevc, 22, "medium", 20, true};
  SampleCodecOptions baseCodec{SampleCodecKind::Hevc, 28, "medium", 15, false};  ///< compression of the base-face crops
  bool baseFace = true;  ///< store base-face crops (for the 2.5D renderer)
  /// Base-face crops for at most this many minutes of the recordings (0: every sentence's), in
  /// sentences spread evenly over the session. The players draw base frames (and the 3D head's
  /// texture) from them; a studio model of hours needs minutes of them (the thesis's base face is
  /// a short recording, §3.4.4), and they are half of a model's bytes (docs/scale.md). Default 30.
  double baseMinutes = 30;
  bool baseToBottom = true;  ///< base-face crops reach the frame's bottom edge (neck and shoulders)
  /// Base-face crops span the base part's projected width, and its height above its centre,
  /// times this (the hair and ears stand out of the head model's base part; the backdrop shows
  /// beyond the crop). Default 2 (docs/player.md, "The base frame's crop").
  double baseMargin = 2.0;
  double resolutionScale = 1.0;  ///< times the resolution that keeps the parts' pixel count
  /// How the normalized samples are resampled from the frames (default bicubic: bilinear
  /// softened the lower face; docs/player.md, "The samples' resampling").
  Resampling resampling = Resampling::Cubic;
  double keepVariance = 0.95;  ///< PCA: share of the variance the components keep
  int maxComponents = 30;      ///< PCA: at most this many components
  int pcaGridWidth = 30;       ///< PCA: sub-sampled width (height follows the part's aspect)
  int visemeLevel = 3;         ///< level of the viseme hierarchy for the lookup table (0..4)
  bool placeMouth = true;      ///< shift the mouth part to the talent's mouth (median of the analysis)
  /// Frames whose head angles jump more than this (degrees) from the median of their ten
  /// neighbours are discarded as pose outliers (a bad pose gives a distorted sample); the
  /// technician can restore them. 0: keep all.
  double poseOutlierDeg = 8.0;
  std::vector<std::string> only;  ///< only these sentences (empty: all)

  bool isValid(std::string* why = nullptr) const;
};

struct BuildModelReport {
  int sentences = 0, built = 0, resumed = 0, failed = 0;
  std::vector<BatchFailure> failures;
  int64_t frames = 0, samples = 0;
  int64_t poseOutliers = 0;  ///< frames discarded as pose outliers
  int expressions = 0;       ///< sentences recorded as expressions (kept as expression segments)
  int withoutAcoustics = 0;  ///< sentences whose sound could not be decoded (no acoustic target from them)
  double seconds = 0;
  bool cancelled = false;
  std::string summary() const;
};

/// What a model is built from.
struct BuildModelInputs {
  const Session& session;       ///< analysed (analysis/ID.csv) and labelled
  CameraIntrinsics camera;      ///< the session's camera (sessionCamera)
  const HeadModel& head;        ///< the head model the analysis used; its parts are normalized
  MaskContours contours;        ///< the parts' mask contours (defaultMaskContours(head))
  std::filesystem::path model;  ///< the model folder to write (resumes an interrupted build)
  /// Called with the finished model's folder before it takes in.model's place: what else
  /// belongs to the model (its head, its grain) is written there, so that a failure leaves the
  /// model that was (a throw from it is the build's). Empty: nothing.
  std::function<void(const std::filesystem::path& built)> beforeInstall = {};
};

/// Builds the model folder in.model from the session. The model is made beside it, in
/// in.model + ".building" (also the resume state of an interrupted build: the extraction of each
/// sentence done), and only a finished model takes in.model's place: a build that fails (a full
/// disk, a crash, a cancel) leaves the model that was there as it was. A rebuild keeps the old
/// model's closure-review.json. onFailure, if set, is told each sentence left out as it happens.
/// Throws DataError if no sentence could be used or in.model holds files that are not a model's
/// (another folder is asked for), IoError if a folder can't be written.
BuildModelReport buildModel(const BuildModelInputs& in, const BuildModelOptions& options, ProgressSink& progress,
                            const std::function<void(const BatchFailure&)>& onFailure = {});

struct AcousticsReport {
  int sentences = 0;  ///< sentences given their frames' sound
  int64_t frames = 0;
  std::vector<BatchFailure> failures;  ///< sentences left without (missing from the session, audio unreadable)
  bool cancelled = false;              ///< nothing was written
};

/// Computes the sound of every frame of a model (FrameAcoustics) from its session's recordings
/// and stores it (one transaction): for models built before build-db stored it. A sentence the
/// session lacks or whose audio cannot be decoded is reported and left without. Throws what
/// ModelDatabase::open throws.
AcousticsReport addModelAcoustics(const Session& session, const std::filesystem::path& modelDir,
                                  ProgressSink& progress);

}  // namespace thead::core
