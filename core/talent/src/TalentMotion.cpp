#include "thead/talent/TalentMotion.h"

#include <algorithm>
#include <cmath>

namespace thead::core {
namespace {
constexpr double kPi = 3.14159265358979323846;
}

bool MotionOptions::isValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(maxAngleDeg > 0 && maxAngleDeg <= 30)) return fail("maxAngleDeg must be in (0, 30]");
  if (!(blinkIntervalSeconds > 0.5)) return fail("blinkIntervalSeconds must exceed 0.5 s");
  if (!(nodSeconds > 0.05)) return fail("nodSeconds must exceed 0.05 s");
  if (!(gazeAwayProbability >= 0 && gazeAwayProbability <= 1)) return fail("gazeAwayProbability must be in [0, 1]");
  return true;
}

std::vector<FaceState> generateMotion(const std::vector<Seconds>& times, const std::vector<Seconds>& accents,
                                      uint64_t seed, const MotionOptions& o) {
  SplitMix64 rng(seed ^ 0x5EED5EEDull);
  // Base motion: three sinusoids per component (0.08 .. 0.7 Hz).
  struct Sine {
    double a, f, ph;
  };
  std::vector<Sine> sines[6];
  for (int c = 0; c < 6; ++c) {
    double amp = c < 3 ? o.swayDeg[c] : o.swayMm[c - 3];
    for (int k = 0; k < 3; ++k)
      sines[c].push_back({amp * rng.uniform(0.3, 0.7), rng.uniform(0.08, 0.7), rng.uniform(0, 2 * kPi)});
  }
  // Nods at accents: a raised cosine on rx (negative: the chin rises, Pose.h), sometimes with an overshoot.
  struct Nod {
    double start, amp, overshoot;
  };
  std::vector<Nod> nods;
  for (Seconds a : accents)
    nods.push_back(
        {a.count() - 0.1, -o.nodDeg * rng.uniform(0.6, 1.2), rng.uniform() < 0.3 ? rng.uniform(0.2, 0.4) : 0.0});
  // Blinks.
  const double end = times.empty() ? 0 : times.back().count() + 1;
  std::vector<double> blinks;
  for (double t = rng.uniform(0.3, o.blinkIntervalSeconds); t < end;
       t += -std::log(std::max(1e-9, rng.uniform())) * o.blinkIntervalSeconds + 0.4)
    blinks.push_back(t);
  // Fixations.
  struct Fix {
    double start;
    glm::dvec2 gaze;
  };
  std::vector<Fix> fixes;
  for (double t = 0; t < end; t += rng.uniform(0.8, 2.5)) {
    glm::dvec2 g = rng.uniform() < o.gazeAwayProbability ? o.deskGazeDeg : glm::dvec2(0.0);
    g += glm::dvec2(rng.uniform(-1.5, 1.5), rng.uniform(-1.0, 1.0));
    fixes.push_back({t, g});
  }

  std::vector<FaceState> out;
  out.reserve(times.size());
  for (Seconds ts : times) {
    const double t = ts.count();
    FaceState s;
    double v[6];
    for (int c = 0; c < 6; ++c) {
      v[c] = 0;
      for (const auto& w : sines[c]) v[c] += w.a * std::sin(2 * kPi * w.f * t + w.ph);
    }
    for (const auto& n : nods) {
      double x = (t - n.start) / o.nodSeconds;
      if (x < 0 || x > 1.5) continue;
      if (x <= 1)
        v[0] += n.amp * 0.5 * (1 - std::cos(2 * kPi * x));
      else
        v[0] -= n.amp * n.overshoot * std::sin(2 * kPi * (x - 1));  // a small rebound
    }
    for (int c = 0; c < 3; ++c) s.head.rotationDeg[c] = std::clamp(v[c], -o.maxAngleDeg, o.maxAngleDeg);
    s.head.shiftMm = {v[3], v[4], v[5]};
    s.eyeOpen = 1;
    for (double b : blinks) {
      double x = t - b;
      if (x < 0) continue;
      if (x < o.blinkCloseSeconds)
        s.eyeOpen = std::min(s.eyeOpen, 1 - x / o.blinkCloseSeconds);
      else if ((x -= o.blinkCloseSeconds) < o.blinkClosedSeconds)
        s.eyeOpen = 0;
      else if ((x -= o.blinkClosedSeconds) < o.blinkOpenSeconds)
        s.eyeOpen = std::min(s.eyeOpen, x / o.blinkOpenSeconds);
    }
    // Gaze: the current fixation, reached by a 40 ms saccade from the previous one.
    size_t k = 0;
    while (k + 1 < fixes.size() && fixes[k + 1].start <= t) ++k;
    glm::dvec2 g = fixes[k].gaze;
    if (k > 0) {
      double x = std::clamp((t - fixes[k].start) / 0.04, 0.0, 1.0);
      g = fixes[k - 1].gaze + (g - fixes[k - 1].gaze) * x;
    }
    s.gazeDeg = g;
    out.push_back(s);
  }
  return out;
}

}  // namespace thead::core
