#pragma once
// The synthesis checked on what a viewer sees (issue 25, goal 3): recorded sentences synthesized
// from their own sound and labels with themselves left out of the search, rendered to MP4, and
// the MP4 analysed by the same analysis as the recording. Its inner lip opening against the
// opening of the samples the script chose (does the analysis read rendered mouths?) and against
// the recording (does the video follow the talent?). `thead evaluate --final-video` prints it.

#include <filesystem>
#include <string>
#include <vector>

#include "thead/analysis/FaceAnalysis.h"
#include "thead/base/Progress.h"
#include "thead/geometry/Camera.h"
#include "thead/pipeline/BlindStrips.h"
#include "thead/player/Synthesize.h"
#include "thead/session/Session.h"

namespace thead::core {

struct FinalVideoOptions {
  std::vector<std::string> sentences;  ///< the session's sentences to synthesize (all of them named must be in it)
  SynthesisOptions synthesis;          ///< fps 0 (the default here): the model's recorded rate
  double closedMm = 1.0;               ///< an opening at most this is closed (ClosureReviewOptions::closedMm)
  double chosenClosedMm = 0.5;         ///< a chosen sample at most this open counts as a closure to render
  bool lowerFace = true;               ///< also measure the lower face (chin, mask border) on video and recording
  /// The videos go here (kept); empty: a temporary folder, removed at the end.
  std::filesystem::path workDir;
  /// Blind strips (BlindStrips.h) go here, pair-01.png ... one a sentence, and key.tsv (pair,
  /// sentence, which strip is the synthesis); empty: none.
  std::filesystem::path stripsDir;
  BlindStripOptions strips;
  int baseFramesPerSentence = 4;  ///< base frames drawn alone and compared with their recordings (0: none)
  /// A drawn base frame's pixel off its recording by more than this is wrong, grey levels.
  double baseWrongLevels = 16;
  FinalVideoOptions() { synthesis.fps = 0; }
  bool isValid(std::string* why = nullptr) const;
};

/// The lower face (goal 6, LowerFaceMeter): the chin measured on the video against the chin of
/// the chosen samples and of the recording (mm below the mouth centre), how much it moves, and
/// around the mouth mask's soft border the luminance inside minus outside and the detail inside
/// over the detail outside, on the video and on the recording (the same frames), and each band's
/// detail on the video against the recording's.
struct LowerFaceFigures {
  double chinChosenCorrelation = NAN, chinRecordedCorrelation = NAN;
  double chinSpread = NAN, recordedChinSpread = NAN;  ///< standard deviation of the chin, mm
  double meanStep = NAN, recordedMeanStep = NAN;      ///< grey levels
  double detailRatio = NAN, recordedDetailRatio = NAN;
  /// The video's detail over the recording's on the same frames, in the band inside the mask
  /// (the mouth sample) and outside it (the base face): below 1, the synthesis is softer.
  double insideDetailOfRecording = NAN, outsideDetailOfRecording = NAN;
  /// The lips' sharpness (LowerFaceMeter::lipSharpness) on the video over the recording's, the
  /// same frames: below 1, softer lips than the recording's (what a viewer tells a synthesis by).
  double lipSharpnessOfRecording = NAN;
  /// The skin's sharpness (LowerFaceMeter::skinSharpness) on the video over the recording's:
  /// the cheeks and chin inside the mask (the mouth sample), the face outside it (the base face).
  double skinInsideSharpnessOfRecording = NAN, skinOutsideSharpnessOfRecording = NAN;
  /// The video's colour against the recording's on the same frames (LowerFaceMeter::colours),
  /// video minus recording in grey levels: B - G (positive: bluer) and R - G (positive: redder)
  /// of the face outside the mask (the base face) and of the skin inside it (the sample's); the
  /// lips' R - G; and the lips' R - G over the inside skin's (positive: lips pinker against the
  /// face than the recording's).
  double outsideBlueCast = NAN, outsideRedCast = NAN, insideBlueCast = NAN, insideRedCast = NAN;
  double lipsRedCast = NAN, lipsRedAgainstSkin = NAN;
};

/// The base frames the videos played (the 2.5D renderer's recorded face) drawn alone over the
/// backdrop, as the renderer draws them, against the recorded frames they were cut from: inside
/// the crop the error is its compression; outside it the backdrop shows, and where the talent's
/// hair or shoulders reached beyond the crop, a viewer sees a cut or a ghost there.
struct BaseFrameFigures {
  int frames = 0;
  double insideError = NAN;        ///< mean |drawn - recorded| luminance inside the crop, grey levels
  double outsideError = NAN;       ///< the same outside the crop
  double outsideWrongShare = NAN;  ///< share of the frame's pixels outside the crop off by more than baseWrongLevels
};

struct FinalVideoSentence {
  std::string id;
  int frames = 0;                    ///< output frames analysed with the face found
  double chosenCorrelation = NAN;    ///< the video's measured opening against the chosen samples'
  double recordedCorrelation = NAN;  ///< against the recording's measured opening (same analysis)
  std::string baseRecording;         ///< the recording most of the video's base frames came from
  LowerFaceFigures lowerFace;
};

struct FinalVideoReport {
  std::vector<FinalVideoSentence> sentences;
  double chosenCorrelation = NAN;     ///< mean over the sentences
  double recordedCorrelation = NAN;   ///< mean over the sentences
  LowerFaceFigures lowerFace;         ///< each figure's mean over the sentences
  int closedChosen = 0;               ///< output frames whose chosen sample is closed
  int closedMeasured = 0;             ///< ... of those the video's analysis measures closed
  std::vector<std::string> failures;  ///< sentences that could not be synthesized or analysed, with why
  std::vector<BlindStripKey> strips;  ///< the key of each pair of strips written, in pair order
  BaseFrameFigures baseFrames;        ///< over all the sentences' base frames drawn
  double seconds = 0;
  std::string summary() const;
  /// The lower-face figures, one line.
  std::string lowerFaceSummary() const;
  /// The colour figures (LowerFaceFigures' casts), one line.
  std::string colourSummary() const;
  /// The base frames' figures, one line.
  std::string baseFrameSummary() const;
};

/// Synthesizes each sentence from its recording and labels (the session's) with it left out of
/// the model, analyses each video with the session's face model, compares. A sentence that
/// fails is reported and the rest go on. Throws DataError for invalid options.
FinalVideoReport checkFinalVideo(const TalkingHead& head, const Session& session, const FaceModel& faceModel,
                                 const CameraIntrinsics& camera, const FinalVideoOptions& options,
                                 ProgressSink& progress);

}  // namespace thead::core
