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
  if (!(outputFps >= 0 && outputFps <= 240))
    return bad("the output frame rate must be in (0, 240] (0: the recorded rate)");
  return true;
}

namespace {

/// The script at the output rate: each output frame's time falls between two selection frames;
/// it takes the nearer one's script frame where a junction blend is under way, and otherwise
/// blends the two chosen samples by its position between them.
std::vector<ScriptFrame> resample(const SelectionDatabase& db, const SelectionResult& sel,
                                  const std::vector<ScriptFrame>& script, double outputFps) {
  const int n = static_cast<int>(script.size());
  if (n == 0 || outputFps <= 0 || !(db.fps > 0) || std::abs(outputFps - db.fps) < 1e-6) return script;
  const int m = std::max(1, static_cast<int>(std::lround(n * outputFps / db.fps)));
  std::vector<ScriptFrame> out(m);
  for (int tau = 0; tau < m; ++tau) {
    const double x = tau * db.fps / outputFps;
    const int k = std::min(n - 1, static_cast<int>(std::floor(x + 1e-9)));
    const double frac = x - k;
    if (frac < 1e-6 || k + 1 >= n || script[k].blend >= 0 || script[k + 1].blend >= 0) {
      out[tau] = script[std::min(n - 1, static_cast<int>(std::lround(x)))];
      continue;
    }
    const bool later = frac > 0.5;  // the main track is the nearer sample
    ScriptFrame& f = out[tau];
    f.step = later ? k + 1 : k;
    f.main = sel.path[f.step].entry;
    const int32_t other = sel.path[later ? k : k + 1].entry;
    if (other != f.main) f.blend = other, f.factor = static_cast<float>(later ? 1 - frac : frac);
  }
  return out;
}

}  // namespace

std::vector<ScriptFrame> makeAnimationScript(const SelectionDatabase& db, const SelectionResult& sel,
                                             const TransitionOptions& o) {
  std::string why;
  if (!o.isValid(&why)) throw DataError("animation script: " + why);
  const int n = static_cast<int>(sel.path.size());
  std::vector<ScriptFrame> script(n);
  for (int t = 0; t < n; ++t) script[t].main = sel.path[t].entry, script[t].step = t;
  // Segment starts.
  std::vector<int> starts{0};
  for (int t = 1; t < n; ++t)
    if (sel.path[t].sequence != sel.path[t - 1].sequence || sel.path[t].frame != sel.path[t - 1].frame + 1)
      starts.push_back(t);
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
        sf.blend = (e < static_cast<int32_t>(db.size()) && db.sequence[e] == db.sequence[a] &&
                    db.frame[e] == db.frame[a] + (tau - t + 1))
                       ? e
                       : a;
        sf.factor = 1.f - f;
      }
    }
  }
  return resample(db, sel, script, o.outputFps);
}

}  // namespace thead::core
