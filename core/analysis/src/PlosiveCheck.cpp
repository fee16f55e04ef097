#include "thead/analysis/PlosiveCheck.h"

#include <algorithm>
#include <cmath>

#include "thead/base/Error.h"
#include "thead/base/Text.h"
#include "thead/labels/LabelFormat.h"

namespace thead::core {

bool PlosiveCheckOptions::isValid(std::string* why) const {
  auto no = [&](const char* w) {
    if (why) *why = w;
    return false;
  };
  if (!(burstSearch.count() > 0 && burstSearch.count() < 1)) return no("burstSearch must be in (0, 1) s");
  if (!(lipSearch.count() > 0 && lipSearch.count() < 2)) return no("lipSearch must be in (0, 2) s");
  if (!(minBurstDb > 0)) return no("minBurstDb must be positive");
  if (!(partingMm > 0) || !(closedMm > 0)) return no("partingMm and closedMm must be positive");
  return true;
}

namespace {

/// Energy (dB) of the first difference of the signal (the high band, where a burst shows) over
/// windows of `win` samples starting every `hop`.
struct Envelope {
  double hopSeconds = 0;
  std::vector<double> db;
  double at(size_t i) const { return db[std::min(i, db.size() - 1)]; }
};

Envelope highBandEnvelope(const AudioBuffer& a, double hopSeconds, double windowSeconds) {
  Envelope e;
  e.hopSeconds = hopSeconds;
  const int64_t n = a.frameCount();
  const int ch = std::max(1, a.channels);
  const int64_t hop = std::max<int64_t>(1, std::llround(hopSeconds * a.sampleRate));
  const int64_t win = std::max<int64_t>(2, std::llround(windowSeconds * a.sampleRate));
  for (int64_t s = 0; s + win <= n; s += hop) {
    double sum = 0;
    for (int64_t k = s + 1; k < s + win; ++k) {
      const double d = a.samples[static_cast<size_t>(k * ch)] - a.samples[static_cast<size_t>((k - 1) * ch)];
      sum += d * d;
    }
    e.db.push_back(10 * std::log10(sum / static_cast<double>(win) + 1e-12));
  }
  return e;
}

}  // namespace

PlosiveCheck checkPlosives(const AudioBuffer& audio, const LabelTimeline& labels, const FaceTrack& track,
                           const PlosiveCheckOptions& o) {
  std::string why;
  if (!o.isValid(&why)) throw DataError("plosive check options: " + why);
  PlosiveCheck out;
  const Tier* phones = labels.phones();
  if (!phones || audio.sampleRate <= 0 || audio.frameCount() == 0) return out;
  constexpr double kHop = 0.001, kWin = 0.005;
  const Envelope env = highBandEnvelope(audio, kHop, kWin);
  const int rise = static_cast<int>(std::lround(kWin / kHop));
  // Frames with a measured opening, in time order.
  std::vector<std::pair<double, double>> opening;
  for (const auto& f : track.frames)
    if (f.found && std::isfinite(f.mouthHeightMm)) opening.emplace_back(f.time, f.mouthHeightMm);

  std::vector<double> offsets;
  for (size_t i = 0; i < phones->intervals.size(); ++i) {
    const LabelInterval& iv = phones->intervals[i];
    const std::string p = toLowerAscii(iv.text);
    if (p != "b" && p != "p") continue;
    PlosiveMeasure m;
    m.index = i;
    m.phone = p;
    m.labelled = iv.range;
    if (i + 1 < phones->intervals.size() && phones->intervals[i + 1].range.begin == iv.range.end) {
      const std::string next = toLowerAscii(phones->intervals[i + 1].text);
      if (next == "b" || next == "p" || next == "m") {
        m.problem = "no release: the lips stay closed into \"" + next + "\"";
        out.plosives.push_back(std::move(m));
        continue;
      }
    }
    // The burst: the steepest rise of the high-band energy near the labelled release.
    const double from = std::max(iv.range.begin.count(), iv.range.end.count() - o.burstSearch.count());
    const double to = iv.range.end.count() + o.burstSearch.count();
    double best = 0;
    std::optional<size_t> at;
    for (auto k = static_cast<size_t>(std::max(0.0, from / kHop)); k < env.db.size() && k * kHop <= to; ++k) {
      if (k < static_cast<size_t>(rise)) continue;
      const double r = env.at(k + rise) - env.at(k - rise);
      if (r > best) best = r, at = k;
    }
    if (at && best >= o.minBurstDb) {
      // The burst starts where the rise begins: the first window within 3 dB of the rise's foot.
      size_t k = *at;
      const double foot = env.at(*at - rise);
      while (k > *at - rise && env.at(k) > foot + 3) --k;
      m.burst = Seconds((static_cast<double>(k) + 0.5 * rise) * kHop);
    } else {
      m.problem = "no burst in the audio";
    }
    if (m.burst) {
      // The lips: of the closures (local minima at most closedMm) near the burst, the one whose
      // parting is nearest to it; parting where the opening crosses minimum + partingMm.
      const double b = m.burst->count();
      std::optional<double> bestPart;
      for (size_t k = 0; k < opening.size(); ++k) {
        const double t = opening[k].first, v = opening[k].second;
        if (t < b - o.lipSearch.count() || t > b + o.lipSearch.count() || v > o.closedMm) continue;
        if (k > 0 && opening[k - 1].second < v) continue;
        if (k + 1 < opening.size() && opening[k + 1].second < v) continue;
        for (size_t j = k + 1; j < opening.size(); ++j) {
          if (opening[j].second >= v + o.partingMm) {
            const auto [t0, v0] = opening[j - 1];
            const auto [t1, v1] = opening[j];
            const double cross = t0 + (t1 - t0) * (v + o.partingMm - v0) / std::max(1e-9, v1 - v0);
            if (std::abs(cross - b) <= o.lipSearch.count() &&
                (!bestPart || std::abs(cross - b) < std::abs(*bestPart - b)))
              bestPart = cross;
            break;
          }
          if (opening[j].first > b + o.lipSearch.count()) break;
        }
      }
      if (bestPart)
        m.lipsPart = Seconds(*bestPart);
      else
        m.problem = opening.empty() ? "no analysis of the video" : "the lips do not close and part near the burst";
    }
    if (auto off = m.offset()) offsets.push_back(off->count());
    out.plosives.push_back(std::move(m));
  }
  out.measured = static_cast<int>(offsets.size());
  if (!offsets.empty()) {
    std::sort(offsets.begin(), offsets.end());
    const size_t h = offsets.size() / 2;
    out.medianOffset = Seconds(offsets.size() % 2 ? offsets[h] : 0.5 * (offsets[h - 1] + offsets[h]));
  }
  return out;
}

PlosiveCheck checkSentencePlosives(const Session& session, const Sentence& sentence,
                                   const PlosiveCheckOptions& options) {
  if (sentence.labels.empty())
    throw DataError("sentence \"" + sentence.id +
                    "\" has no labels (label the session first: thead session label SESSION)");
  const std::filesystem::path csv = session.analysisCsv(sentence.id);
  if (!std::filesystem::exists(csv))
    throw DataError("sentence \"" + sentence.id +
                    "\" has no analysis (analyse the session first: thead analyze SESSION)");
  const AudioBuffer audio = decodeAudio(session.resolve(sentence.audio.empty() ? sentence.video : sentence.audio));
  return checkPlosives(audio, readLabels(session.resolve(sentence.labels)), readFaceTrackCsv(csv), options);
}

std::optional<Seconds> SessionPlosiveReport::quantile(double q) const {
  if (offsets.empty()) return std::nullopt;
  const size_t k = std::min(offsets.size() - 1, static_cast<size_t>(std::clamp(q, 0.0, 1.0) * offsets.size()));
  return Seconds(offsets[k]);
}

SessionPlosiveReport checkSessionPlosives(const Session& session, const std::vector<std::string>& only,
                                          ProgressSink& progress, const PlosiveCheckOptions& options) {
  SessionPlosiveReport report;
  const auto& list = session.sentences();
  for (size_t i = 0; i < list.size(); ++i) {
    const Sentence& s = list[i];
    if (!only.empty() && std::find(only.begin(), only.end(), s.id) == only.end()) continue;
    if (progress.cancelRequested()) {
      report.cancelled = true;
      break;
    }
    progress.report(static_cast<double>(i) / list.size(), s.id);
    try {
      const PlosiveCheck c = checkSentencePlosives(session, s, options);
      report.sentences.push_back({s.id, c.plosives.size(), c.measured, c.medianOffset});
      report.plosives += c.plosives.size();
      for (const auto& p : c.plosives)
        if (auto o = p.offset()) report.offsets.push_back(o->count());
    } catch (const Error& e) {
      report.failures.push_back({s.id, e.what()});
    }
  }
  std::sort(report.offsets.begin(), report.offsets.end());
  progress.report(1.0, "plosives checked");
  return report;
}

}  // namespace thead::core
