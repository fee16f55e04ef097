#pragma once
// `thead talent record`: a recording session of the virtual talent, with its ground truth.
//
// For each sentence: TTS audio and phonemes (Flite), the mouth from the phonemes by
// coarticulation (Coarticulation.h), head motion, blinks and gaze (TalentMotion.h), rendered
// (VirtualTalent.h) and written as a normal session sentence -- video/ID.mp4 (H.264 with the
// sound), audio/ID.wav, the transcript in the manifest -- plus truth/ID.csv (the face track of
// FaceTrack.h, exact) and truth/ID.phn (the phoneme timeline the audio was made from). The
// camera goes in calibration.json. Sentences are rendered in parallel through the batch runner:
// an interrupted recording resumes where it stopped.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "thead/base/Progress.h"
#include "thead/geometry/Camera.h"
#include "thead/model/HeadModel.h"
#include "thead/render/Renderer.h"
#include "thead/session/BatchRunner.h"

namespace thead::core {

/// The built-in sentence list (resources/corpus/demo-sentences.txt).
extern const std::string_view kDemoSentences;

/// n sentences: the built-in list first, then sentences of the GRID grammar ("bin blue at f two
/// now") drawn with the seed.
std::vector<std::string> talentSentences(int n, uint64_t seed);

struct TalentRecordOptions {
  int fps = 30;                   ///< 25, 30 or 60
  int width = 640, height = 480;  ///< even, 64..4096
  uint64_t seed = 1;              ///< motion, blinks, gaze, noise: same seed, same session
  RendererKind renderer = RendererKind::Auto;
  int jobs = 0;  ///< parallel sentences; 0 = one per core
  int crf = 12;  ///< H.264 quality of the videos (near lossless)
  bool isValid(std::string* why = nullptr) const;
};

struct TalentRecordReport {
  BatchReport batch;
  std::string renderer;      ///< what rendered the frames
  int64_t frames = 0;        ///< frames rendered in this run
  double renderSeconds = 0;  ///< summed over jobs: rendering the pictures
  double encodeSeconds = 0;  ///< summed over jobs: TTS, encoding and writing
};

/// Records (or resumes recording) the sentences into a session folder, created if needed.
/// Throws DataError for invalid options or no sentences; per-sentence failures are in the
/// report.
TalentRecordReport recordTalentSession(const std::filesystem::path& sessionDir,
                                       const std::vector<std::string>& sentences, const HeadModel& model,
                                       const TalentRecordOptions& options, ProgressSink& progress,
                                       const std::function<void(const BatchFailure&)>& onFailure = {});

}  // namespace thead::core
