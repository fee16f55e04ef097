#include "thead/player/MotionExtraction.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "thead/base/Error.h"
#include "thead/base/Random.h"
#include "thead/labels/LabelTimeline.h"

namespace thead::core {

bool MotionExtractionOptions::isValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(halfWindowSeconds > 0.05 && halfWindowSeconds <= 3)) return fail("the half window must be within 0.05..3 s");
  if (!(minPeakDeg >= 0)) return fail("the smallest motion must be >= 0 degrees");
  return tts.isValid(why);
}

std::string MotionExtractionReport::summary() const {
  char buf[400];
  auto share = [&](const char* k) {
    auto it = kinds.find(k);
    return placed ? (it == kinds.end() ? 0.0 : static_cast<double>(it->second) / placed) : 0.0;
  };
  std::snprintf(buf, sizeof buf,
                "%d sentences, %d pitch accents predicted, %d placed on the recordings: nod %.2f, nod+overshoot %.2f, "
                "sideways %.2f, "
                "none %.2f (the thesis: 0.42, 0.18, 0.20, 0.20)",
                sentences, accents, placed, share("nod"), share("nod+overshoot"), share("sideways"), share("none"));
  std::string out = buf;
  if (controls > 0) {
    std::snprintf(buf, sizeof buf,
                  "\ncontrol, a random time of the same sentence for each accent: a motion at %.2f of them; mean peak "
                  "%.2f degrees at accents, %.2f at random times",
                  static_cast<double>(controlMotions) / controls, accentPeakDeg, controlPeakDeg);
    out += buf;
  }
  return out;
}

std::vector<Seconds> transferAccentsByPhones(const LabelTimeline& tts,
                                             const std::vector<std::pair<std::string, TimeRange>>& segments) {
  std::vector<Seconds> out;
  const Tier* ph = tts.phones();
  if (!ph) return out;
  std::vector<const LabelInterval*> a;
  for (const auto& iv : ph->intervals)
    if (!isSilenceLabel(iv.text)) a.push_back(&iv);
  std::vector<const std::pair<std::string, TimeRange>*> b;
  for (const auto& s : segments)
    if (!isSilenceLabel(s.first)) b.push_back(&s);
  if (a.empty() || b.empty()) return out;
  // Edit distance with back pointers: match (0 if the labels agree, 1 if not), insert, delete.
  const size_t n = a.size(), m = b.size();
  std::vector<std::vector<int>> d(n + 1, std::vector<int>(m + 1));
  for (size_t i = 0; i <= n; ++i) d[i][0] = static_cast<int>(i);
  for (size_t j = 0; j <= m; ++j) d[0][j] = static_cast<int>(j);
  for (size_t i = 1; i <= n; ++i)
    for (size_t j = 1; j <= m; ++j)
      d[i][j] =
          std::min({d[i - 1][j - 1] + (a[i - 1]->text == b[j - 1]->first ? 0 : 1), d[i - 1][j] + 1, d[i][j - 1] + 1});
  std::vector<int> match(n, -1);
  for (size_t i = n, j = m; i > 0 && j > 0;) {
    if (d[i][j] == d[i - 1][j - 1] + (a[i - 1]->text == b[j - 1]->first ? 0 : 1)) {
      if (a[i - 1]->text == b[j - 1]->first) match[i - 1] = static_cast<int>(j - 1);
      --i, --j;
    } else if (d[i][j] == d[i - 1][j] + 1) {
      --i;
    } else {
      --j;
    }
  }
  for (Seconds t : pitchAccents(tts)) {
    for (size_t i = 0; i < n; ++i) {
      const TimeRange& r = a[i]->range;
      if (t < r.begin || t >= r.end) continue;
      if (match[i] >= 0) {
        const TimeRange& q = b[match[i]]->second;
        const double x = (t - r.begin).count() / std::max(1e-6, r.duration().count());
        out.push_back(q.begin + Seconds(x * q.duration().count()));
      }
      break;
    }
  }
  return out;
}

MotionLibrary extractMotionLibrary(const ModelDatabase& model, const MotionExtractionOptions& o, ProgressSink& progress,
                                   MotionExtractionReport* report) {
  std::string why;
  if (!o.isValid(&why)) throw DataError("motion extraction: " + why);
  MotionExtractionReport rep;
  MotionLibrary lib;
  SplitMix64 rng(0xC0417A01ull);
  double peakSum = 0, controlPeakSum = 0;
  int peaks = 0;
  auto peakOf = [](const MotionSegment& m) {
    double p = 0;
    for (const auto& r : m.rotationDeg) p = std::max({p, std::abs(r.x), std::abs(r.y), std::abs(r.z)});
    return p;
  };
  const std::vector<ModelSentence> sentences = model.sentences();
  for (size_t si = 0; si < sentences.size(); ++si) {
    if (progress.cancelRequested()) break;
    const ModelSentence& s = sentences[si];
    progress.report(static_cast<double>(si) / sentences.size(), "head motions around accents");
    if (s.transcript.empty() || !(s.fps > 0)) continue;
    ++rep.sentences;
    std::vector<ModelFrame> frames = model.frames(s.id);
    frames.erase(std::remove_if(frames.begin(), frames.end(), [](const ModelFrame& f) { return f.discarded; }),
                 frames.end());
    if (frames.size() < 10) continue;
    // Angles per frame number relative to the sentence's median pose; gaps interpolated.
    const int64_t first = frames.front().frame, last = frames.back().frame;
    std::vector<glm::dvec3> angles(static_cast<size_t>(last - first + 1));
    glm::dvec3 med;
    for (int k = 0; k < 3; ++k) {
      std::vector<double> v;
      for (const auto& f : frames) v.push_back(f.pose.rotationDeg[k]);
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      med[k] = v[v.size() / 2];
    }
    for (size_t k = 0; k + 1 < frames.size(); ++k) {
      const int64_t a = frames[k].frame, b = frames[k + 1].frame;
      for (int64_t f = a; f < b; ++f) {
        const double x = static_cast<double>(f - a) / (b - a);
        angles[f - first] = (1 - x) * frames[k].pose.rotationDeg + x * frames[k + 1].pose.rotationDeg - med;
      }
    }
    angles.back() = frames.back().pose.rotationDeg - med;
    TtsResult tts = synthesize(s.transcript, o.tts);
    const std::vector<Seconds> predicted = pitchAccents(tts.timeline);
    rep.accents += static_cast<int>(predicted.size());
    const std::vector<Seconds> placed = transferAccentsByPhones(tts.timeline, model.segments(s.id));
    for (Seconds t : placed) {
      ++rep.placed;
      const int accentFrame = static_cast<int>(std::lround(t.count() * s.fps)) - static_cast<int>(first);
      const int half = static_cast<int>(std::lround(o.halfWindowSeconds * s.fps));
      auto m = normalizeMotion(angles, s.fps, accentFrame, half, o.minPeakDeg);
      // The control at a random frame of the sentence, away from its ends as accents are.
      const int n = static_cast<int>(angles.size());
      if (n > 2 * half + 4) {
        const int at = half + 2 + static_cast<int>(rng.uniform() * (n - 2 * half - 4));
        ++rep.controls;
        if (auto c = normalizeMotion(angles, s.fps, at, half, o.minPeakDeg))
          ++rep.controlMotions, controlPeakSum += peakOf(*c);
      }
      if (m) peakSum += peakOf(*m), ++peaks;
      if (!m) {
        ++rep.kinds["none"];
        continue;
      }
      char src[96];
      std::snprintf(src, sizeof src, "%s@%.2f", s.id.c_str(), t.count());
      m->source = src;
      ++rep.kinds[std::string(prosodicMotionName(m->kind))];
      lib.motions.push_back(std::move(*m));
    }
  }
  rep.accentPeakDeg = peaks ? peakSum / peaks : 0;
  rep.controlPeakDeg = rep.controlMotions ? controlPeakSum / rep.controlMotions : 0;
  progress.report(1.0, "head motions around accents");
  if (report) *report = rep;
  return lib;
}

}  // namespace thead::core
