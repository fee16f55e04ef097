#include "thead/synthesis/Evaluation.h"

#include <algorithm>
#include <cmath>

#include "thead/base/Error.h"

namespace thead::core {

LeaveOneOutResult leaveOneOut(const SelectionDatabase& db, const std::string& sentence, const SelectionOptions& o, double closedMm) {
  const int32_t seq = db.sequenceOf(sentence);
  if (seq < 0) throw DataError("the model has no sentence \"" + sentence + "\" to leave out");
  LeaveOneOutResult r;
  r.sentence = sentence;
  for (size_t e = 0; e < db.size(); ++e)
    if (db.sequence[e] == seq) {
      r.target.push_back(static_cast<Phoneme>(db.phoneme[e]));
      r.recorded.push_back(db.opening.empty() ? NAN : db.opening[e]);
    }
  SelectionDatabase rest = db.without(seq);
  SelectionResult s = selectUnits(rest, r.target, o);
  r.graphNodes = s.graphNodes;
  r.averageSegmentLength = s.averageSegmentLength();
  r.averageTargetCost = s.averageTargetCost();
  int junctions = 0;
  for (size_t t = 0; t < s.path.size(); ++t) {
    r.synthesized.push_back(rest.opening.empty() ? NAN : rest.opening[s.path[t].entry]);
    if (t > 0 && (s.path[t].sequence != s.path[t - 1].sequence || s.path[t].frame != s.path[t - 1].frame + 1)) {
      r.averageJunctionDistance += rest.visualDistance(s.path[t].entry, s.path[t - 1].entry);
      ++junctions;
    }
  }
  if (junctions) r.averageJunctionDistance /= junctions;
  // Correlation and RMS over frames where both are measured.
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0, se = 0;
  int n = 0;
  for (size_t t = 0; t < r.recorded.size(); ++t) {
    const double x = r.recorded[t], y = r.synthesized[t];
    if (!std::isfinite(x) || !std::isfinite(y)) continue;
    sx += x, sy += y, sxx += x * x, syy += y * y, sxy += x * y, se += (x - y) * (x - y), ++n;
  }
  if (n > 1) {
    const double vx = sxx - sx * sx / n, vy = syy - sy * sy / n;
    r.correlation = vx > 0 && vy > 0 ? (sxy - sx * sy / n) / std::sqrt(vx * vy) : 0;
    r.rmsMm = std::sqrt(se / n);
  }
  // Closures: every m, b, p segment of the target needs a closed chosen sample within +-1 frame.
  auto bilabial = [](Phoneme p) { return p == Phoneme::M || p == Phoneme::B || p == Phoneme::P; };
  const int frames = static_cast<int>(r.target.size());
  for (int t = 0; t < frames;) {
    if (!bilabial(r.target[t])) {
      ++t;
      continue;
    }
    int end = t;
    while (end + 1 < frames && bilabial(r.target[end + 1])) ++end;
    ++r.closures;
    bool hit = false;
    for (int k = std::max(0, t - 1); k <= std::min(frames - 1, end + 1); ++k)
      if (std::isfinite(r.synthesized[k]) && r.synthesized[k] <= closedMm) hit = true;
    r.closuresHit += hit;
    t = end + 1;
  }
  return r;
}

}  // namespace thead::core
