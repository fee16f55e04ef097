#pragma once
// The animation script (thesis §3.3.9, Fig. 3.8): the chosen samples as a main track, and at each
// junction of recorded segments a blend into the other segment over k frames, k proportional to
// the visual distance at the junction and bounded by minLen and maxLen. The blending track plays
// the other segment's recorded continuation (frames before its start, or after the previous
// segment's end), so the blend is a pixel blend of two moving mouths ("motion blur"), not a
// cross-fade of stills. The script is at the output frame rate: where it differs from the
// recorded rate the selection is resampled, an output frame between two consecutively chosen
// samples blending them by its position in time.

#include <cstdint>
#include <string>
#include <vector>

#include "thead/synthesis/UnitSelection.h"

namespace thead::core {

struct TransitionOptions {
  int minLen = 2;                  ///< frames of the shortest blend (0: none below the threshold)
  int maxLen = 8;                  ///< frames of the longest
  double framesPerDistance = 6.0;  ///< blend length per unit of visual distance at the junction
  double outputFps = 30;           ///< frame rate of the script (0: the database's)
  bool isValid(std::string* why = nullptr) const;
};

struct ScriptFrame {
  int32_t main = -1;   ///< database entry of the main track
  int32_t blend = -1;  ///< entry blended in, or -1
  float factor = 0;    ///< weight of the blend (0..1); the main track has 1 - factor
  int32_t step = -1;   ///< the selection frame (path index) of the main track
};

/// The script of a selection: one frame per output frame (duration kept: round(n x outputFps /
/// db.fps) frames for a path of n). Throws DataError for invalid options.
std::vector<ScriptFrame> makeAnimationScript(const SelectionDatabase& db, const SelectionResult& selection,
                                             const TransitionOptions& options);

}  // namespace thead::core
