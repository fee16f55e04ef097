#include "thead/player/VisualProsody.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include <nlohmann/json.hpp>

#include "thead/base/Error.h"
#include "thead/base/JsonFields.h"
#include "thead/base/Random.h"
#include "thead/base/Text.h"
#include "thead/phonetics/Phoneme.h"

namespace thead::core {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A smooth bump 0 -> 1 -> 0 over [0, 1] (raised cosine).
double bump(double x) { return x <= 0 || x >= 1 ? 0.0 : 0.5 - 0.5 * std::cos(2 * kPi * x); }

MotionSegment shaped(ProsodicMotion kind, double seconds, double accentAt, const std::function<glm::dvec3(double)>& f) {
  MotionSegment m;
  m.kind = kind;
  m.fps = 30;
  m.source = "built-in";
  const int n = std::max(3, static_cast<int>(std::lround(seconds * m.fps)));
  for (int i = 0; i < n; ++i) m.rotationDeg.push_back(f(static_cast<double>(i) / (n - 1)));
  m.rotationDeg.front() = m.rotationDeg.back() = glm::dvec3(0.0);
  m.accentFrame = static_cast<int>(std::lround(accentAt * (n - 1)));
  return m;
}

}  // namespace

std::string_view prosodicMotionName(ProsodicMotion k) {
  switch (k) {
    case ProsodicMotion::Nod:
      return "nod";
    case ProsodicMotion::NodOvershoot:
      return "nod+overshoot";
    case ProsodicMotion::Sideways:
      return "sideways";
  }
  return "?";
}

std::optional<ProsodicMotion> prosodicMotionFromName(std::string_view n) {
  for (auto k : {ProsodicMotion::Nod, ProsodicMotion::NodOvershoot, ProsodicMotion::Sideways})
    if (prosodicMotionName(k) == n) return k;
  return std::nullopt;
}

MotionLibrary MotionLibrary::builtIn() {
  MotionLibrary lib;
  // Simple nods: chin down (rx > 0, Pose.h) and back, the lowest point just after the accent.
  for (auto [deg, s] : {std::pair{2.5, 0.5}, std::pair{3.5, 0.65}})
    lib.motions.push_back(
        shaped(ProsodicMotion::Nod, s, 0.35, [deg = deg](double x) { return glm::dvec3(deg * bump(x), 0, 0); }));
  // Nods with an overshoot: down, then up past the frontal pose by about 40%, then back.
  for (auto [deg, s] : {std::pair{3.0, 0.8}, std::pair{2.2, 0.7}})
    lib.motions.push_back(shaped(ProsodicMotion::NodOvershoot, s, 0.25, [deg = deg](double x) {
      return glm::dvec3(x < 0.5 ? deg * bump(2 * x) : -0.4 * deg * bump(2 * x - 1), 0, 0);
    }));
  // Sudden sideways motions: a quick turn with some tilt (a fifth of the time up), slow return.
  for (double side : {1.0, -1.0})
    lib.motions.push_back(shaped(ProsodicMotion::Sideways, 0.7, 0.2, [side](double x) {
      const double y = x < 0.2 ? std::sin(0.5 * kPi * x / 0.2) : 0.5 + 0.5 * std::cos(kPi * (x - 0.2) / 0.8);
      return glm::dvec3(0.5, 3.0 * side, 1.2 * side) * y;
    }));
  return lib;
}

std::vector<const MotionSegment*> MotionLibrary::of(ProsodicMotion kind) const {
  std::vector<const MotionSegment*> out;
  for (const auto& m : motions)
    if (m.kind == kind) out.push_back(&m);
  return out;
}

void MotionLibrary::write(const std::filesystem::path& path) const {
  nlohmann::ordered_json j;
  j["format"] = "thead-motion-library";
  j["version"] = 1;
  nlohmann::ordered_json arr = nlohmann::ordered_json::array();
  for (const auto& m : motions) {
    nlohmann::ordered_json r = nlohmann::ordered_json::array();
    for (const auto& a : m.rotationDeg)
      r.push_back({std::round(a.x * 1000) / 1000, std::round(a.y * 1000) / 1000, std::round(a.z * 1000) / 1000});
    arr.push_back({{"kind", prosodicMotionName(m.kind)},
                   {"fps", m.fps},
                   {"accent_frame", m.accentFrame},
                   {"source", m.source},
                   {"rotation_deg", r}});
  }
  j["motions"] = arr;
  writeTextFile(path, j.dump(1) + "\n");
}

MotionLibrary MotionLibrary::read(const std::filesystem::path& path) {
  const auto ctx = ErrorContext::inFile(path);
  nlohmann::json j = nlohmann::json::parse(readTextFile(path).utf8, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("format") || j["format"] != "thead-motion-library")
    throw DataError("not a motion library (thead-motion-library JSON)", ctx);
  MotionLibrary lib;
  try {
    if (jsonWholeOr<int>(j, "version", 0) != 1)
      throw DataError("motion library of version " + j["version"].dump() + "; this program reads version 1", ctx);
    for (const auto& r : j.at("motions")) {
      MotionSegment m;
      auto k = prosodicMotionFromName(r.at("kind").get<std::string>());
      if (!k) throw DataError("unknown motion kind \"" + r.at("kind").get<std::string>() + "\"", ctx);
      m.kind = *k;
      m.fps = r.at("fps").get<double>();
      m.accentFrame = jsonWhole<int>(r.at("accent_frame"));
      m.source = r.value("source", "");
      for (const auto& a : r.at("rotation_deg"))
        m.rotationDeg.emplace_back(a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>());
      if (!(m.fps > 0) || m.rotationDeg.size() < 2 || m.accentFrame < 0 ||
          m.accentFrame >= static_cast<int>(m.rotationDeg.size()))
        throw DataError("a motion with a bad rate, length or accent frame", ctx);
      lib.motions.push_back(std::move(m));
    }
  } catch (const nlohmann::json::exception& e) {
    throw DataError(std::string("malformed motion library: ") + e.what(), ctx);
  }
  return lib;
}

ProsodicMotion classifyMotion(const std::vector<glm::dvec3>& r) {
  double nodMin = 0, nodMax = 0, side = 0;
  size_t iMin = 0, iMax = 0;
  for (size_t i = 0; i < r.size(); ++i) {
    if (r[i].x < nodMin) nodMin = r[i].x, iMin = i;
    if (r[i].x > nodMax) nodMax = r[i].x, iMax = i;
    side = std::max(side, std::max(std::abs(r[i].y), std::abs(r[i].z)));
  }
  const double nod = std::max(-nodMin, nodMax);
  if (side > nod) return ProsodicMotion::Sideways;
  // The main swing, then one the other way after it.
  const bool down = -nodMin >= nodMax;
  const double main = down ? -nodMin : nodMax, other = down ? nodMax : -nodMin;
  const bool after = down ? iMax > iMin : iMin > iMax;
  return other > main / 3 && after ? ProsodicMotion::NodOvershoot : ProsodicMotion::Nod;
}

std::optional<MotionSegment> normalizeMotion(const std::vector<glm::dvec3>& a, double fps, int accent, int maxHalf,
                                             double minPeakDeg, int extend) {
  const int n = static_cast<int>(a.size());
  if (accent < 2 || accent >= n - 2 || maxHalf < 2) return std::nullopt;
  auto dist = [&](int i) { return glm::length(a[i]); };
  // The frames nearest the frontal pose on either side, not at the accent itself.
  int lo = accent - 1, hi = accent + 1;
  for (int i = accent - 1; i >= std::max(0, accent - maxHalf); --i)
    if (dist(i) < dist(lo)) lo = i;
  for (int i = accent + 1; i <= std::min(n - 1, accent + maxHalf); ++i)
    if (dist(i) < dist(hi)) hi = i;
  if (hi - lo < 4) return std::nullopt;
  std::vector<glm::dvec3> seg;
  for (int i = lo; i <= hi; ++i) seg.push_back(a[i]);
  // Extend each end by a cubic from the end pose to zero with zero slope at the frontal end:
  // p(s) = e (1 - 3 s^2 + 2 s^3) for s in [0, 1] away from the segment.
  std::vector<glm::dvec3> out;
  const glm::dvec3 first = seg.front(), last = seg.back();
  for (int k = extend; k >= 1; --k) {
    const double s = static_cast<double>(k) / extend;
    out.push_back(first * (1 - 3 * s * s + 2 * s * s * s));
  }
  const int accentFrame = static_cast<int>(out.size()) + (accent - lo);
  out.insert(out.end(), seg.begin(), seg.end());
  for (int k = 1; k <= extend; ++k) {
    const double s = static_cast<double>(k) / extend;
    out.push_back(last * (1 - 3 * s * s + 2 * s * s * s));
  }
  out.front() = out.back() = glm::dvec3(0.0);
  double peak = 0;
  for (const auto& r : out) peak = std::max({peak, std::abs(r.x), std::abs(r.y), std::abs(r.z)});
  if (peak < minPeakDeg) return std::nullopt;
  MotionSegment m;
  m.fps = fps;
  m.accentFrame = accentFrame;
  m.rotationDeg = std::move(out);
  m.kind = classifyMotion(m.rotationDeg);
  return m;
}

bool VisualProsodyOptions::isValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  for (double p : {nodProbability, overshootProbability, sidewaysProbability})
    if (!(p >= 0 && p <= 1)) return fail("motion probabilities must be in [0, 1]");
  if (nodProbability + overshootProbability + sidewaysProbability > 1 + 1e-9)
    return fail("the motion probabilities sum to more than 1");
  if (!(motionScale >= 0 && motionScale <= 5)) return fail("motionScale must be in [0, 5]");
  if (!(basePeriodMinSeconds > 0 && basePeriodMaxSeconds >= basePeriodMinSeconds))
    return fail("base periods: 0 < min <= max");
  if (!(maxAngleDeg > 0 && maxAngleDeg <= 30)) return fail("maxAngleDeg must be in (0, 30]");
  if (!(reactiveNodDeg >= 0 && reactiveNodSeconds > 0)) return fail("reactive nods: degrees >= 0, seconds > 0");
  return true;
}

HeadMotionPlan planHeadMotion(int frames, double fps, const std::vector<Seconds>& accents,
                              const std::vector<Seconds>& jaw, const MotionLibrary& lib, uint64_t seed,
                              const VisualProsodyOptions& o) {
  std::string why;
  if (!o.isValid(&why)) throw DataError("head motion: " + why);
  if (!(fps > 0) || frames < 0) throw DataError("head motion: a positive frame rate and a frame count");
  HeadMotionPlan plan;
  plan.frames.assign(static_cast<size_t>(frames), HeadMotion{});
  SplitMix64 rng(seed ^ 0x9E3779B97F4A7C15ull);
  // Base motion: three sinusoids of random amplitude, period and phase per component.
  for (int c = 0; c < 6; ++c) {
    const double amp = c < 3 ? o.baseAmplitudeDeg[c] : o.baseShiftMm[c - 3];
    for (int k = 0; k < 3; ++k) {
      const double a = amp * rng.uniform(0.2, 0.5),
                   period = rng.uniform(o.basePeriodMinSeconds, o.basePeriodMaxSeconds), ph = rng.uniform(0, 2 * kPi);
      for (int i = 0; i < frames; ++i) {
        const double v = a * std::sin(2 * kPi * i / fps / period + ph);
        if (c < 3)
          plan.frames[i].rotationDeg[c] += v;
        else
          plan.frames[i].shiftMm[c - 3] += v;
      }
    }
  }
  auto superimpose = [&](const MotionSegment& m, double at, double scale) {
    for (int i = 0; i < frames; ++i) {
      const double x = (i / fps - at) * m.fps + m.accentFrame;  // position in the segment's frames
      if (x < 0 || x > static_cast<double>(m.rotationDeg.size() - 1)) continue;
      const size_t j = static_cast<size_t>(x);
      const double f = x - j;
      const glm::dvec3 r =
          j + 1 < m.rotationDeg.size() ? m.rotationDeg[j] * (1 - f) + m.rotationDeg[j + 1] * f : m.rotationDeg[j];
      plan.frames[i].rotationDeg += scale * r;
    }
  };
  const ProsodicMotion kinds[3] = {ProsodicMotion::Nod, ProsodicMotion::NodOvershoot, ProsodicMotion::Sideways};
  const double probs[3] = {o.nodProbability, o.overshootProbability, o.sidewaysProbability};
  for (Seconds t : accents) {
    double u = rng.uniform(), acc = 0;
    int pick = -1;
    for (int k = 0; k < 3; ++k)
      if (u < (acc += probs[k])) {
        pick = k;
        break;
      }
    if (pick < 0) {
      plan.events.push_back({t, "none", ""});
      continue;
    }
    auto options = lib.of(kinds[pick]);
    if (options.empty()) {
      plan.events.push_back({t, "none", "no " + std::string(prosodicMotionName(kinds[pick])) + " in the library"});
      continue;
    }
    const MotionSegment* m = options[static_cast<size_t>(rng.uniform() * options.size()) % options.size()];
    superimpose(*m, t.count(), o.motionScale * rng.uniform(0.8, 1.2));
    plan.events.push_back({t, std::string(prosodicMotionName(kinds[pick])), m->source});
  }
  if (o.reactiveNodDeg > 0) {
    MotionSegment nod;
    nod.fps = fps;
    const int n = std::max(3, static_cast<int>(std::lround(o.reactiveNodSeconds * fps)));
    for (int i = 0; i < n; ++i)
      nod.rotationDeg.emplace_back(o.reactiveNodDeg * bump(static_cast<double>(i) / (n - 1)), 0, 0);
    for (Seconds t : jaw) {
      superimpose(nod, t.count(), 1.0);
      plan.events.push_back({t, "reactive nod", "jaw opening after a closure"});
    }
  }
  for (auto& f : plan.frames)
    f.rotationDeg = glm::clamp(f.rotationDeg, glm::dvec3(-o.maxAngleDeg), glm::dvec3(o.maxAngleDeg));
  std::sort(plan.events.begin(), plan.events.end(), [](const auto& a, const auto& b) { return a.time < b.time; });
  return plan;
}

std::vector<Seconds> pitchAccents(const LabelTimeline& tl) {
  std::vector<Seconds> out;
  const Tier* t = tl.findTier("tones");
  if (!t) return out;
  for (const auto& p : t->points)
    if (p.text.find('*') != std::string::npos) out.push_back(p.time);  // H*, L*, L+H*, H*+L ...; not L-L% or H-H%
  return out;
}

std::vector<Seconds> jawOpenings(const LabelTimeline& tl) {
  std::vector<Seconds> out;
  const Tier* ph = tl.phones();
  if (!ph) return out;
  for (size_t i = 1; i < ph->intervals.size(); ++i) {
    auto prev = phonemeFromName(ph->intervals[i - 1].text), cur = phonemeFromName(ph->intervals[i].text);
    if (prev && cur && isBilabial(*prev) && isVowel(*cur) &&
        ph->intervals[i - 1].range.end == ph->intervals[i].range.begin)
      out.push_back(ph->intervals[i].range.begin);
  }
  return out;
}

}  // namespace thead::core
