#pragma once
// The skin's grain (issue 25, goal 6): a sample drawn by the 2.5D renderer has been resampled
// twice and compressed, and is smoother than the recorded face around it. As compositors regrain
// an inserted plate, and as AV1's film-grain synthesis restores what its encoder removed, the
// renderer adds luminance noise to each part of the level this calibration measures: recorded
// frames of the model re-rendered with their own samples at their own poses, the pixel-scale
// detail inside each part's opaque mask compared with the recording's there. Beyond the thesis.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "thead/base/Progress.h"
#include "thead/player/TalkingHead.h"
#include "thead/session/Session.h"

namespace thead::core {

struct GrainOptions {
  int frames = 72;             ///< recorded frames re-rendered (spread over the sentences). Default 72.
  int framesPerSentence = 3;   ///< of each sentence visited. Default 3.
  double detailSigmaPx = 1.0;  ///< detail: mean |I - Gaussian(I, this sigma)| of the luminance. Default 1.
  double maxSd = 6.0;          ///< the most noise given a part (grey levels, sd). Default 6.
  /// The parts measured and grained. Default the mouth and "base", the base-face crops (their
  /// grain goes over the whole frame the 2.5D renderer starts from: the crops are compressed
  /// harder than the samples, and a grained mouth on a smooth face shows). Not the eyes: what
  /// their samples lose is structure (lid edges, the iris), which noise does not give back;
  /// there it shows as a noisy patch on the smoother forehead.
  std::vector<std::string> parts{"mouth", "base"};
  bool isValid(std::string* why = nullptr) const;
};

/// One part's figures: the detail (grey levels) inside its opaque mask on the recording and on
/// the re-rendered frames, and the noise (sd, grey levels) that adds the difference back.
struct PartGrain {
  std::string part;
  int frames = 0;
  double recordedDetail = 0, renderedDetail = 0;
  double sd = 0;
  /// The re-rendered frames' fine texture against the recording's (detailCorrelation, without
  /// grain): how much of the recorded texture the sample's resampling and compression keep.
  double textureCorrelation = NAN;
  /// The re-rendered frames' colour minus the recording's over the part's opaque region, grey
  /// levels: B - G (positive: bluer) and R - G (positive: redder). What the sample's storage and
  /// its colour match to the face under it leave as a cast.
  double blueShift = NAN, redShift = NAN;
};

struct GrainReport {
  std::vector<PartGrain> parts;
  std::vector<std::string> problems;  ///< sentences or frames that could not be read, with the reason
  double seconds = 0;
  bool cancelled = false;
  std::string summary() const;
};

/// Measures the grain each normalized part of head named in options.parts (and the base face,
/// "base": the base-face crop pasted on the backdrop against the recording, inside the crop)
/// needs, from the recordings of session (the session the model was built from). Frames whose video cannot be read are
/// reported in problems and skipped. Throws DataError for invalid options.
GrainReport calibrateGrain(const TalkingHead& head, const Session& session, const GrainOptions& options,
                           ProgressSink& progress);

/// The grain file of a model folder (MODEL/grain.json): per part the noise sd, with the detail
/// figures it came from. A model without one renders without grain.
std::filesystem::path grainFile(const std::filesystem::path& modelDir);
void writeGrain(const std::filesystem::path& modelDir, const GrainReport& report);
/// Per part the sd (grey levels); empty when the model has no grain file. Throws DataError
/// naming the file for a file that is not one (bad JSON, a negative or huge sd).
std::map<std::string, double> readGrain(const std::filesystem::path& modelDir);

}  // namespace thead::core
