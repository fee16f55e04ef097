#pragma once
// Maps between the phone sets found in label files and lexicons and the thesis alphabet:
//   cmu    CMUdict's 39 ARPAbet phones, upper case, optional stress digits (AH0 = schwa ax)
//   flite  Flite's US phones (pau for silence, ax, axr)
//   timit  TIMIT's 61 labels: closures bcl dcl gcl pcl tcl kcl fold into their stops;
//          h#, pau and epi are silence; dx, nx, hv, ux, ix, axr, ax-h, eng map to their nearest
//          thesis units
//   thesis the thesis alphabet itself (diphthong names accepted and split)

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "thead/labels/LabelTimeline.h"
#include "thead/phonetics/Phoneme.h"

namespace thead::core {

enum class PhoneSet { Thesis, Cmu, Flite, Timit };

std::string_view phoneSetName(PhoneSet set);
std::optional<PhoneSet> phoneSetFromName(std::string_view name);

/// One label of a phone set in thesis units.
struct PhoneMapping {
  std::vector<Phoneme> units;  ///< empty: unknown label; two units for a diphthong
  bool closure = false;        ///< a TIMIT stop closure, merged with the release that follows
  bool known() const { return !units.empty(); }
};

/// Maps one label (ASCII case-insensitive; CMU stress digits allowed).
PhoneMapping mapPhone(PhoneSet set, std::string_view label);

/// The phone set a tier's labels most likely come from: TIMIT if it has h# or closures, CMU if
/// its labels are upper case or carry stress digits, Flite if it has pau or axr, else thesis.
PhoneSet guessPhoneSet(const Tier& phones);

struct ThesisPhoneTier {
  Tier tier;                               ///< labels are thesis names ("sil" for silence)
  std::vector<std::string> unknownLabels;  ///< distinct labels that could not be mapped (kept as they were)
};

/// Converts a phone tier to the thesis alphabet: diphthongs split at their midpoint, TIMIT
/// closures joined to their release (a closure without a release becomes the stop), runs of
/// silence merged into one interval. With splitDiphthongs false, a diphthong stays one interval
/// labelled with its DARPAbet name (aw ay ey oy er el en em), for comparing label files whose
/// diphthong midpoints mean nothing.
ThesisPhoneTier toThesisPhones(const Tier& phones, PhoneSet from, bool splitDiphthongs = true);

}  // namespace thead::core
