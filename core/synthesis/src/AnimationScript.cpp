#include "thead/synthesis/AnimationScript.h"

#include <algorithm>
#include <cmath>

#include "thead/base/Error.h"

namespace thead::core {

bool TransitionOptions::isValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (minLen < 0 || maxLen < minLen) return bad("transitions need 0 <= minlen <= maxlen");
  if (!(framesPerDistance >= 0)) return bad("the blend length per distance must not be negative");
  return true;
}

std::vector<ScriptFrame> makeAnimationScript(const SelectionDatabase& db, const SelectionResult& sel, const TransitionOptions& o) {
  std::string why;
  if (!o.isValid(&why)) throw DataError("animation script: " + why);
  const int n = static_cast<int>(sel.path.size());
  std::vector<ScriptFrame> script(n);
  for (int t = 0; t < n; ++t) script[t].main = sel.path[t].entry;
  // Segment starts.
  std::vector<int> starts{0};
  for (int t = 1; t < n; ++t)
    if (sel.path[t].sequence != sel.path[t - 1].sequence || sel.path[t].frame != sel.path[t - 1].frame + 1) starts.push_back(t);
  starts.push_back(n);
  for (size_t s = 1; s + 1 < starts.size(); ++s) {
    const int t = starts[s];  // first frame of the new segment
    const int32_t a = sel.path[t - 1].entry, b = sel.path[t].entry;
    const double d = db.visualDistance(a, b);
    int len = std::clamp(static_cast<int>(std::lround(o.framesPerDistance * d)), o.minLen, o.maxLen);
    // Never past the middle of either neighbouring segment.
    const int before = t - starts[s - 1], after = starts[s + 1] - t;
    const int h = std::min({(len + 1) / 2, before / 2, after / 2});  // half the window (an odd length rounds up)
    for (int tau = t - h; tau < t + h; ++tau) {
      const float f = static_cast<float>((tau - (t - h) + 0.5) / (2.0 * h));  // 0 -> 1 across the window
      ScriptFrame& sf = script[tau];
      if (tau < t) {
        // Main: the old segment; blend: the new segment's recorded frames before its start.
        const int32_t e = b - (t - tau);
        sf.blend = (e >= 0 && db.sequence[e] == db.sequence[b] && db.frame[e] == db.frame[b] - (t - tau)) ? e : b;
        sf.factor = f;
      } else {
        // Main: the new segment; blend: the old segment played on past its end.
        const int32_t e = a + (tau - t + 1);
        sf.blend = (e < static_cast<int32_t>(db.size()) && db.sequence[e] == db.sequence[a] && db.frame[e] == db.frame[a] + (tau - t + 1)) ? e : a;
        sf.factor = 1.f - f;
      }
    }
  }
  return script;
}

}  // namespace thead::core
