#pragma once
// Blind strips (issue 25, goal 6): the way a viewer judges a synthesis -- ten frames of the lower
// face 160 ms apart from the synthesized video and the same from its recording, one strip above
// the other in an order drawn at random, with the key kept in a file of its own so that the judge
// writes a guess before reading it.
#include <cstdint>
#include <filesystem>
#include <string>

#include "thead/analysis/FaceTrack.h"

namespace thead::core {

struct BlindStripOptions {
  int frames = 10;            ///< frames a strip
  double stepSeconds = 0.16;  ///< apart
  double scale = 2.0;         ///< each crop enlarged by this (the lower face of a 360x288 video is ~70 px)
  /// Mixed into the seed that draws each pair's order: another value, other orders for the same
  /// videos (a judge who has read one key judges the next set blind). Default 0. Not 0: the
  /// strips' start is drawn too, anywhere the sentence leaves room for them after 0.4 s, so that
  /// the next set shows other frames (the same moment in both strips of a pair), not the
  /// recordings' strips the judge has seen keyed, and the pairs are numbered in a drawn order
  /// (FinalVideoCheck), not the sentences'.
  uint64_t orderSeed = 0;
  bool isValid(std::string* why = nullptr) const;
};

/// Which strip of a pair is the synthesis.
struct BlindStripKey {
  std::string sentence;
  bool synthesisOnTop = false;
  int pair = 0;  ///< the pair's number (pair-NN.png) where a set of strips is written; 0 unset
};

/// Writes `picture` (PNG): strips "A" (top) and "B" of the lower face (a box 2.4 mouth widths
/// across, from the nose to below the chin, centred on each video's median mouth over the
/// sentence, moved inside the frame where it would leave it) of `synthesized` and `recorded`, in the order `seed`
/// draws. Each video's crops come from its own track (the synthesis plays another recording's head position). Returns
/// the key. Throws DataError when a video cannot be read or neither track found the mouth.
BlindStripKey writeBlindStrips(const std::filesystem::path& synthesized, const FaceTrack& synthesizedTrack,
                               const std::filesystem::path& recorded, const FaceTrack& recordedTrack,
                               const std::string& sentence, const std::filesystem::path& picture, uint64_t seed,
                               const BlindStripOptions& options = {});

}  // namespace thead::core
