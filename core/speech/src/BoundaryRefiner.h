#pragma once
// Internal: refinement of the decoder's phone boundaries (10 ms frames) on the signal itself.
//  - speech/silence boundaries move to where the short-time energy crosses a level between
//    the recording's noise floor and its speech level (not before a stop: its closure is
//    silent and belongs to the stop);
//  - other boundaries move, within a few milliseconds, to the strongest spectral change.
#include "thead/labels/LabelTimeline.h"
#include "thead/media/Audio.h"

namespace thead::core::detail {

struct RefineOptions {
  bool silence = true;
  bool spectral = true;
  double silenceSearch = 0.06;    ///< s either side of the decoder's boundary
  double spectralSearch = 0.015;  ///< s either side
  double minPhone = 0.012;        ///< s: no phone shorter than this after refinement
};

/// Refines the boundaries of a phone tier in the thesis alphabet ("sil" for silence), in place.
void refineBoundaries(Tier& phones, const AudioBuffer& audio16kMono, const RefineOptions& options);

}  // namespace thead::core::detail
