#include "thead/synthesis/PathTable.h"

#include <cmath>
#include <cstdio>

namespace thead::core {
namespace {

std::string name(Phoneme p) { return std::string(phonemeName(p)); }

/// "left-centre+right" of position t in a per-frame phoneme list at(0..n-1), the neighbours
/// being the phonemes of the segments before and after t's.
template <typename At>
std::string triphone(At at, size_t n, size_t t) {
  size_t a = t, b = t;
  while (a > 0 && at(a - 1) == at(t)) --a;
  while (b + 1 < n && at(b + 1) == at(t)) ++b;
  return (a > 0 ? name(at(a - 1)) : "sil") + "-" + name(at(t)) + "+" + (b + 1 < n ? name(at(b + 1)) : "sil");
}

}  // namespace

std::string bestPathTsv(const SelectionDatabase& db, const SelectionResult& r) {
  std::string tsv =
      "frame\ttarget\tchosen\taccumulated\ttarget_cost\tconcat_cost\tsentence\tsample_frame\topening_mm\n";
  for (size_t t = 0; t < r.path.size(); ++t) {
    const SelectedFrame& f = r.path[t];
    // The chosen sample's triphone within its own sentence.
    size_t lo = f.entry, hi = f.entry;
    while (lo > 0 && db.sequence[lo - 1] == db.sequence[f.entry]) --lo;
    while (hi + 1 < db.size() && db.sequence[hi + 1] == db.sequence[f.entry]) ++hi;
    const std::string chosen =
        triphone([&](size_t i) { return static_cast<Phoneme>(db.phoneme[lo + i]); }, hi - lo + 1, f.entry - lo);
    const std::string wanted = triphone([&](size_t i) { return r.path[i].target; }, r.path.size(), t);
    char opening[32] = "";
    if (!db.opening.empty() && std::isfinite(db.opening[f.entry]))
      std::snprintf(opening, sizeof opening, "%.2f", db.opening[f.entry]);
    char line[320];
    std::snprintf(line, sizeof line, "%zu\t%s\t%s\t%.4f\t%.4f\t%.4f\t%s\t%d\t%s\n", t, wanted.c_str(), chosen.c_str(),
                  f.accumulated, f.targetCost, f.concatCost, db.sequenceNames[f.sequence].c_str(), f.frame, opening);
    tsv += line;
  }
  return tsv;
}

}  // namespace thead::core
