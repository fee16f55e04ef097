#pragma once
// Mouth trajectories from a phoneme timeline with Cohen and Massaro's dominance-function
// coarticulation model (Cohen & Massaro 1993; the model thesis §3.3.1 contrasts with
// sample-based synthesis): every phone has a target value per articulatory parameter and a
// dominance that decays exponentially away from the phone's centre,
//     D_s(t) = alpha_s * exp(-theta_s * |t - centre_s|^c),
// and the parameter at time t is the dominance-weighted mean of the targets,
//     F(t) = sum_s D_s(t) T_s / sum_s D_s(t).
// Bilabials (m, b, p) dominate strongly with targets past closure, so the lips really close
// during them; labiodentals and rounded sounds dominate more than alveolars and velars, whose
// lip shape comes from their neighbours.

#include <string>
#include <vector>

#include "thead/base/Time.h"
#include "thead/labels/LabelTimeline.h"
#include "thead/phonetics/Phoneme.h"
#include "thead/talent/FaceState.h"

namespace thead::core {

struct ArticulationTarget {
  MouthShape shape;   ///< targets (lip heights may be negative: pressed past closure)
  double alpha = 1;   ///< dominance magnitude
  double theta = 12;  ///< dominance decay, 1/s
};

struct CoarticulationOptions {
  double exponent = 1.0;  ///< c of the dominance function
  /// Time the lips lead the sound (s): visible articulation starts slightly before the audio.
  double anticipation = 0.02;
  bool isValid(std::string* why = nullptr) const;
};

class CoarticulationModel {
 public:
  /// The built-in targets for the 36 phonemes and silence.
  CoarticulationModel();
  const ArticulationTarget& target(Phoneme p) const { return targets_[index(p)]; }
  ArticulationTarget& target(Phoneme p) { return targets_[index(p)]; }

  /// The mouth at each time, from a phone tier in the thesis alphabet (unknown labels count as
  /// silence). Lip heights are clamped at zero (closed).
  std::vector<MouthShape> trajectory(const Tier& phones, const std::vector<Seconds>& times,
                                     const CoarticulationOptions& options = {}) const;

 private:
  std::vector<ArticulationTarget> targets_;
};

}  // namespace thead::core
