#pragma once
// How close an automatic phone alignment is to a reference (hand labels, or the TTS's own
// timeline): the share of phone boundaries within 10, 20 and 25 ms, the mean absolute error,
// per phone class; and the bilabial closures (m, b, p) that matter most for lip sync.
//
// Both tiers are mapped to the thesis alphabet first (TIMIT closure + release = one stop;
// h#, pau, epi = silence; diphthongs kept whole). The two label sequences are then matched by
// edit distance; a boundary is scored where the phone after it is matched on both sides.

#include <map>
#include <string>
#include <vector>

#include "thead/labels/LabelTimeline.h"
#include "thead/phonetics/PhoneSet.h"

namespace thead::core {

struct BoundaryStats {
  std::vector<double> errors;  ///< hyp - ref per scored boundary, seconds (negative: early)
  size_t count() const { return errors.size(); }
  double within(double seconds) const;  ///< fraction of boundaries off by at most this
  double meanAbsError() const;          ///< seconds
  double meanError() const;             ///< seconds, signed: the bias
};

struct ClosureStats {
  int reference = 0;                ///< bilabial closures in the reference
  int found = 0;                    ///< overlapped by an m/b/p of the hypothesis
  std::vector<double> onsetErrors;  ///< hyp onset - ref onset (negative: closes early), seconds
  double foundRate() const { return reference ? static_cast<double>(found) / reference : 0.0; }
  double onsetWithin(double seconds) const;
  double meanOnsetError() const;
};

struct AlignmentEvaluation {
  int referencePhones = 0, hypothesisPhones = 0, matchedPhones = 0;
  BoundaryStats all;
  std::map<std::string, BoundaryStats> byClass;  ///< class of the phone after the boundary
  ClosureStats closures;

  /// Adds another evaluation's figures (pooling sentences).
  void add(const AlignmentEvaluation& other);
  /// A table a person reads.
  std::string report() const;
};

/// The class of a thesis phone for the per-class figures: vowel, stop, nasal, fricative,
/// affricate, liquid-glide, silence.
std::string phoneClass(std::string_view thesisLabel);

/// Compares a hypothesis phone tier with a reference one (each in its own phone set).
AlignmentEvaluation evaluateAlignment(const Tier& reference, PhoneSet referenceSet, const Tier& hypothesis,
                                      PhoneSet hypothesisSet);

/// The reference time of each decoded boundary
/// where the phone after it is matched (edit distance over labels mapped to the thesis
/// alphabet, diphthongs whole, as evaluateAlignment scores them): pairs of
/// (index k of the decoded interval that starts at the boundary, reference time in seconds).
std::vector<std::pair<size_t, double>> matchedBoundaries(const Tier& reference, PhoneSet referenceSet,
                                                         const Tier& decoded, PhoneSet decodedSet);

}  // namespace thead::core
