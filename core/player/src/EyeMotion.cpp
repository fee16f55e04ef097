#include "thead/player/EyeMotion.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "thead/base/Error.h"
#include "thead/base/Random.h"

namespace thead::core {

bool BlinkOptions::isValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(meanIntervalSeconds > minOpenSeconds && minOpenSeconds >= 0))
    return fail("blinks: mean interval must exceed the shortest open time");
  if (!(closingSeconds > 0 && closedSeconds >= 0 && openingSeconds > 0))
    return fail("blinks: phase lengths must be positive");
  if (!(doubleBlinkProbability >= 0 && doubleBlinkProbability < 1))
    return fail("blinks: double-blink probability in [0, 1)");
  return true;
}

std::vector<EyeFrame> blinkSequence(int frames, double fps, uint64_t seed, const BlinkOptions& o) {
  std::string why;
  if (!o.isValid(&why)) throw DataError(why);
  if (!(fps > 0)) throw DataError("blinks: a positive frame rate");
  SplitMix64 rng(seed ^ 0xB1B1B1B1ull);
  std::vector<EyeFrame> out(static_cast<size_t>(std::max(0, frames)));
  if (!o.enabled) return out;  // open eyes throughout
  const double dt = 1 / fps;
  // Leaving the open state is a Poisson process after the shortest open time: the hazard per
  // frame that keeps the mean interval.
  const double hazard = dt / (o.meanIntervalSeconds - o.minOpenSeconds);
  EyeState state = EyeState::Open;
  double inState = rng.uniform(0, o.meanIntervalSeconds);  // start somewhere in an open period
  double length = 0;
  auto phaseLength = [&](double mean) { return std::max(dt, mean * rng.uniform(0.7, 1.3)); };
  for (auto& f : out) {
    switch (state) {
      case EyeState::Open:
        if (inState >= o.minOpenSeconds && rng.uniform() < hazard)
          state = EyeState::Closing, inState = 0, length = phaseLength(o.closingSeconds);
        break;
      case EyeState::Closing:
        if (inState >= length) state = EyeState::Closed, inState = 0, length = phaseLength(o.closedSeconds);
        break;
      case EyeState::Closed:
        if (inState >= length) state = EyeState::Opening, inState = 0, length = phaseLength(o.openingSeconds);
        break;
      case EyeState::Opening:
        if (inState >= length) {
          const bool again = rng.uniform() < o.doubleBlinkProbability;
          state = again ? EyeState::Closing : EyeState::Open, inState = 0,
          length = again ? phaseLength(o.closingSeconds) : 0;
        }
        break;
    }
    f.state = state;
    const double x = length > 0 ? std::clamp((inState + 0.5 * dt) / length, 0.0, 1.0) : 0;
    f.openness = state == EyeState::Open ? 1 : state == EyeState::Closing ? 1 - x : state == EyeState::Closed ? 0 : x;
    inState += dt;
  }
  return out;
}

bool GazeOptions::isValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(awayProbability >= 0 && awayProbability <= 1)) return fail("gaze: away probability in [0, 1]");
  if (!(fixationMinSeconds > 0 && fixationMaxSeconds >= fixationMinSeconds && deskMaxSeconds > 0))
    return fail("gaze: fixation times");
  if (!(microSaccadeDeg >= 0 && microSaccadeSeconds > 0 && saccadeSeconds > 0)) return fail("gaze: saccade parameters");
  if (!(std::abs(deskDeg.x) <= 40 && std::abs(deskDeg.y) <= 40)) return fail("gaze: the desk point within 40 degrees");
  return true;
}

std::vector<glm::dvec2> gazeSequence(int frames, double fps, uint64_t seed, const GazeOptions& o) {
  std::string why;
  if (!o.isValid(&why)) throw DataError(why);
  if (!(fps > 0)) throw DataError("gaze: a positive frame rate");
  SplitMix64 rng(seed ^ 0x6A2Eull);
  std::vector<glm::dvec2> out(static_cast<size_t>(std::max(0, frames)));
  const double end = frames / fps;
  // Targets: fixations, each with its small saccades; the eyes move to each in saccadeSeconds.
  struct Target {
    double t;
    glm::dvec2 at;
  };
  std::vector<Target> targets;
  bool away = false;
  for (double t = 0; t < end + 1;) {
    away = !away && rng.uniform() < o.awayProbability;
    const glm::dvec2 point = away ? o.deskDeg : glm::dvec2(0.0);
    const double len =
        away ? rng.uniform(0.3, o.deskMaxSeconds) : rng.uniform(o.fixationMinSeconds, o.fixationMaxSeconds);
    for (double u = t; u < t + len;) {
      targets.push_back({u, point + glm::dvec2(rng.normal(), rng.normal()) * (o.microSaccadeDeg / 2)});
      u += std::max(0.08, -std::log(std::max(1e-9, rng.uniform())) * o.microSaccadeSeconds);
    }
    t += len;
  }
  size_t k = 0;
  glm::dvec2 from(0.0);
  for (int i = 0; i < frames; ++i) {
    const double t = i / fps;
    while (k + 1 < targets.size() && targets[k + 1].t <= t) from = targets[k].at, ++k;
    const double x = std::clamp((t - targets[k].t) / o.saccadeSeconds, 0.0, 1.0);
    out[i] = k == 0 ? targets[0].at : from + (targets[k].at - from) * x;
  }
  return out;
}

EyeSamples::EyeSamples(const std::vector<ModelFrame>& frames) {
  std::vector<double> h;
  for (const auto& f : frames)
    if (!f.discarded && std::isfinite(f.eyeHeightMm)) h.push_back(f.eyeHeightMm);
  if (h.size() < 10)
    throw DataError("the model has too few eye samples with a measured lid gap (" + std::to_string(h.size()) + ")");
  // (two order statistics: the 60th and the 1st percentile)
  const auto open = h.begin() + static_cast<std::ptrdiff_t>(h.size() * 6 / 10);
  std::nth_element(h.begin(), open, h.end());
  openMm_ = *open;
  const auto closed = h.begin() + static_cast<std::ptrdiff_t>(h.size() / 100);
  std::nth_element(h.begin(), closed, open);
  closedMm_ = *closed;
  const double span = std::max(0.1, openMm_ - closedMm_);
  auto openness = [&](double mm) { return std::clamp((mm - closedMm_) / span, 0.0, 1.0); };
  // Group by sentence (frames come in sentence order).
  std::map<std::string, std::vector<const ModelFrame*>> bySentence;
  std::vector<std::string> order;
  std::vector<const ModelFrame*>* current = nullptr;  // the last frame's sentence's
  const std::string* currentName = nullptr;
  for (const auto& f : frames) {
    if (f.discarded || !std::isfinite(f.eyeHeightMm)) continue;
    if (!currentName || f.sentence != *currentName) {
      auto [it, added] = bySentence.try_emplace(f.sentence);
      if (added) order.push_back(f.sentence);
      current = &it->second, currentName = &it->first;
    }
    current->push_back(&f);
  }
  for (const auto& s : order) {
    const auto& v = bySentence[s];
    // Open runs: consecutive frames with the lids at least 80% open.
    Run run;
    auto flush = [&] {
      if (run.ids.size() >= 10) runs_.push_back(run);
      run = Run{};
    };
    for (size_t i = 0; i < v.size(); ++i) {
      const bool consecutive = i > 0 && v[i]->frame == v[i - 1]->frame + 1;
      if (!consecutive) flush();
      if (openness(v[i]->eyeHeightMm) >= 0.8)
        run.ids.push_back(v[i]->id), run.times.push_back(v[i]->time);
      else
        flush();
    }
    flush();
    // Recorded blinks: a local minimum under 25% open, with open frames within four either side.
    for (size_t i = 1; i + 1 < v.size(); ++i) {
      const double o = openness(v[i]->eyeHeightMm);
      if (o > 0.25 || v[i]->eyeHeightMm > v[i - 1]->eyeHeightMm || v[i]->eyeHeightMm > v[i + 1]->eyeHeightMm) continue;
      size_t a = i, b = i;
      while (a > 0 && i - a < 5 && v[a - 1]->frame == v[a]->frame - 1 && openness(v[a]->eyeHeightMm) < 0.8) --a;
      while (b + 1 < v.size() && b - i < 5 && v[b + 1]->frame == v[b]->frame + 1 && openness(v[b]->eyeHeightMm) < 0.8)
        ++b;
      if (openness(v[a]->eyeHeightMm) < 0.6 || openness(v[b]->eyeHeightMm) < 0.6) continue;
      Blink bl;
      for (size_t k = a; k <= b; ++k) bl.ids.push_back(v[k]->id), bl.openness.push_back(openness(v[k]->eyeHeightMm));
      bl.closedAt = i - a;
      blinks_.push_back(std::move(bl));
      i = b;
    }
  }
  if (runs_.empty()) {
    // No run of ten open frames: the most open frames, one run of stills.
    Run r;
    for (const auto& f : frames)
      if (!f.discarded && std::isfinite(f.eyeHeightMm) && openness(f.eyeHeightMm) >= 0.8 && r.ids.size() < 30)
        r.ids.push_back(f.id), r.times.push_back(f.time);
    runs_.push_back(r);
  }
}

std::vector<int64_t> EyeSamples::choose(const std::vector<EyeFrame>& seq, double fps, uint64_t seed) const {
  SplitMix64 rng(seed ^ 0xE1E5ull);
  std::vector<int64_t> out(seq.size(), -1);
  size_t run = static_cast<size_t>(rng.uniform() * runs_.size()) % runs_.size();
  double runStart = 0;  // output time at which the current run's first frame plays
  const Blink* blink = nullptr;
  for (size_t i = 0; i < seq.size(); ++i) {
    const double t = i / fps;
    if (seq[i].state == EyeState::Open) {
      blink = nullptr;
      const Run& r = runs_[run];
      double local = r.times.front() + (t - runStart);
      if (local > r.times.back()) {  // the run is over: another one, from its start
        run = static_cast<size_t>(rng.uniform() * runs_.size()) % runs_.size();
        runStart = t;
        local = runs_[run].times.front();
      }
      const Run& cur = runs_[run];
      const size_t k =
          static_cast<size_t>(std::upper_bound(cur.times.begin(), cur.times.end(), local + 1e-9) - cur.times.begin());
      out[i] = cur.ids[k == 0 ? 0 : k - 1];
      continue;
    }
    if (!blink) {
      if (blinks_.empty()) {
        out[i] = i ? out[i - 1] : runs_[run].ids.front();
        continue;
      }
      blink = &blinks_[static_cast<size_t>(rng.uniform() * blinks_.size()) % blinks_.size()];
    }
    // The recorded blink's frame nearest the openness wanted, on its closing side while
    // closing and its opening side while opening.
    size_t lo = 0, hi = blink->ids.size() - 1;
    if (seq[i].state == EyeState::Closing)
      hi = blink->closedAt;
    else if (seq[i].state == EyeState::Opening)
      lo = blink->closedAt;
    else
      lo = hi = blink->closedAt;
    size_t best = lo;
    for (size_t k = lo; k <= hi; ++k)
      if (std::abs(blink->openness[k] - seq[i].openness) < std::abs(blink->openness[best] - seq[i].openness)) best = k;
    out[i] = blink->ids[best];
    // After a blink the open run goes on from where it would have been.
  }
  return out;
}

}  // namespace thead::core
