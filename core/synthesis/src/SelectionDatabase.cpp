#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <unordered_map>

#include "SelectionKernels.h"
#include "thead/base/Error.h"
#include "thead/database/ModelDatabase.h"
#include "thead/phonetics/VisemeHierarchy.h"
#include "thead/synthesis/UnitSelection.h"

namespace thead::core {

namespace detail {

/// The lists of the lookup table for a viseme level and context extents.
std::vector<SelectionDatabase::CandidateList> makeLists(const SelectionDatabase& db, int level, int nl, int nr,
                                                        std::array<int16_t, kPhonemeCount>& listOf,
                                                        std::vector<uint8_t>& byEntry) {
  const VisemeHierarchy& vh = VisemeHierarchy::builtin();
  const int m = static_cast<int>(db.size()), span = nl + nr + 1;
  std::map<int, int> listOfClass;
  std::vector<SelectionDatabase::CandidateList> lists;
  std::vector<int> classOf(kPhonemeCount);
  for (int p = 0; p < kPhonemeCount; ++p) classOf[p] = vh.classOf(level, static_cast<Phoneme>(p));
  std::vector<int> present(kPhonemeCount, 0);
  for (uint8_t p : db.phoneme) present[p] = 1;
  std::map<int, bool> classPresent;
  for (int p = 0; p < kPhonemeCount; ++p) classPresent[classOf[p]] = classPresent[classOf[p]] || present[p];
  for (int p = 0; p < kPhonemeCount; ++p) {
    if (!classPresent[classOf[p]]) continue;
    auto [it, added] = listOfClass.emplace(classOf[p], static_cast<int>(lists.size()));
    if (added) lists.emplace_back();
    listOf[p] = static_cast<int16_t>(it->second);
  }
  // Nothing of a class in the database: every entry is a candidate.
  const int everyone = static_cast<int>(lists.size());
  lists.emplace_back();
  for (int p = 0; p < kPhonemeCount; ++p)
    if (!classPresent[classOf[p]]) listOf[p] = static_cast<int16_t>(everyone);
  for (int e = 0; e < m; ++e) {
    lists[listOf[db.phoneme[e]]].entries.push_back(e);
    lists[everyone].entries.push_back(e);
  }
  std::vector<int32_t> first(m), last(m);
  for (int e = 0; e < m; ++e) first[e] = (e > 0 && db.sequence[e - 1] == db.sequence[e]) ? first[e - 1] : e;
  for (int e = m - 1; e >= 0; --e) last[e] = (e + 1 < m && db.sequence[e + 1] == db.sequence[e]) ? last[e + 1] : e;
  byEntry.resize(static_cast<size_t>(m) * span);
  for (int e = 0; e < m; ++e)
    for (int i = 0; i < span; ++i)
      byEntry[static_cast<size_t>(e) * span + i] = db.phoneme[std::clamp(e + i - nl, first[e], last[e])];
  for (auto& l : lists) {
    // Groups of equal context, in order of first appearance.
    std::unordered_map<std::string_view, uint32_t> groupOf;
    std::vector<uint32_t> group(l.entries.size());
    std::vector<int32_t> firstOf;
    for (size_t k = 0; k < l.entries.size(); ++k) {
      const std::string_view key(
          reinterpret_cast<const char*>(byEntry.data()) + static_cast<size_t>(l.entries[k]) * span, span);
      auto [it, added] = groupOf.emplace(key, static_cast<uint32_t>(firstOf.size()));
      if (added) firstOf.push_back(l.entries[k]);
      group[k] = it->second;
    }
    const size_t g = firstOf.size();
    l.groupStart.assign(g + 1, 0);
    for (uint32_t x : group) ++l.groupStart[x + 1];
    for (size_t i = 0; i < g; ++i) l.groupStart[i + 1] += l.groupStart[i];
    l.groupEntries.resize(l.entries.size());
    std::vector<uint32_t> fill(l.groupStart.begin(), l.groupStart.end() - 1);
    for (size_t k = 0; k < l.entries.size(); ++k) l.groupEntries[fill[group[k]]++] = l.entries[k];
    l.contexts.resize(g * span);
    for (int i = 0; i < span; ++i)
      for (size_t x = 0; x < g; ++x) l.contexts[i * g + x] = byEntry[static_cast<size_t>(firstOf[x]) * span + i];
  }
  return lists;
}

}  // namespace detail

using detail::makeLists;

void contextKeys(const uint8_t* phoneme, size_t count, std::vector<std::array<uint32_t, 3>>& out) {
  for (size_t i = 0; i < count;) {
    size_t j = i;
    while (j + 1 < count && phoneme[j + 1] == phoneme[i]) ++j;
    const uint32_t prev = i > 0 ? phoneme[i - 1] : 255u, next = j + 1 < count ? phoneme[j + 1] : 255u, ph = phoneme[i];
    const size_t len = j - i + 1;
    for (size_t k = i; k <= j; ++k) {
      const uint32_t fifth = static_cast<uint32_t>(5 * (k - i) / len);
      out.push_back({(prev << 24) | (ph << 16) | (next << 8) | fifth, (1u << 30) | (ph << 8) | fifth, (1u << 31) | ph});
    }
    i = j + 1;
  }
}

void SelectionDatabase::buildLookup(int level, int nl, int nr) {
  visemeLevel = std::clamp(level, 0, VisemeHierarchy::builtin().levelCount() - 1);
  contextNl = nl, contextNr = nr;
  lists = makeLists(*this, visemeLevel, nl, nr, listOf, contexts);
  for (auto& m : contextOpening) m.clear();
  if (opening.empty()) return;
  std::vector<std::array<uint32_t, 3>> keys;
  std::array<std::unordered_map<uint32_t, std::pair<double, int>>, 3> sums;
  for (size_t e = 0; e < size();) {
    size_t f = e;
    while (f < size() && sequence[f] == sequence[e]) ++f;
    keys.clear();
    contextKeys(phoneme.data() + e, f - e, keys);
    for (size_t k = e; k < f; ++k) {
      if (!std::isfinite(opening[k])) continue;
      for (size_t l = 0; l < 3; ++l) {
        auto& s = sums[l][keys[k - e][l]];
        s.first += opening[k], ++s.second;
      }
    }
    e = f;
  }
  for (size_t l = 0; l < 3; ++l)
    for (const auto& [key, s] : sums[l]) contextOpening[l][key] = {static_cast<float>(s.first / s.second), s.second};
}

float SelectionDatabase::meanOpening(const std::array<uint32_t, 3>& key, int* level) const {
  for (size_t l = 0; l < 3; ++l) {
    auto it = contextOpening[l].find(key[l]);
    if (it != contextOpening[l].end() && it->second.second >= 3) {
      if (level) *level = static_cast<int>(l);
      return it->second.first;
    }
  }
  if (level) *level = -1;
  return NAN;
}

float SelectionDatabase::visualDistance(int32_t a, int32_t b) const {
  const float* x = features.data() + static_cast<size_t>(a) * featureCount;
  const float* y = features.data() + static_cast<size_t>(b) * featureCount;
  float s = 0;
  for (int i = 0; i < featureCount; ++i) s += (x[i] - y[i]) * (x[i] - y[i]);
  return featureCount ? std::sqrt(s / featureCount) : 0.f;
}

SelectionDatabase SelectionDatabase::fromModel(const ModelDatabase& model) { return fromModel(model, model.frames()); }

SelectionDatabase SelectionDatabase::fromModel(const ModelDatabase& model, const std::vector<ModelFrame>& frames) {
  SelectionDatabase db;
  LabelledFeatures lf = model.labelledFeatures();
  std::vector<FeatureDiscrimination> w = model.featureWeights();
  struct Where {
    int32_t sequence, frame;
    float opening;
  };
  std::unordered_map<int64_t, Where> where;  // frame id -> its sequence, frame number and opening
  where.reserve(frames.size());
  std::unordered_map<std::string, int32_t> sequences;
  // Each sentence's frame rate from its frames' times (first and last frame).
  std::map<std::string, std::pair<const ModelFrame*, const ModelFrame*>> span;
  for (const auto& f : frames) {
    auto [it, added] = sequences.emplace(f.sentence, static_cast<int32_t>(sequences.size()));
    if (added) db.sequenceNames.push_back(f.sentence);
    where[f.id] = {it->second, static_cast<int32_t>(f.frame), static_cast<float>(f.openingMm)};
    auto& [lo, hi] = span.try_emplace(f.sentence, &f, &f).first->second;
    if (f.frame < lo->frame) lo = &f;
    if (f.frame > hi->frame) hi = &f;
  }
  std::vector<std::pair<double, std::string>> rates;
  for (const auto& [id, fl] : span)
    if (fl.second->time > fl.first->time + 1e-6)
      rates.emplace_back((fl.second->frame - fl.first->frame) / (fl.second->time - fl.first->time), id);
  if (!rates.empty()) {
    auto [lo, hi] = std::minmax_element(rates.begin(), rates.end());
    if (hi->first > lo->first * 1.01)
      throw DataError(model.dir().string() + ": sentences recorded at different frame rates (" + lo->second + " at " +
                      std::to_string(lo->first) + " fps, " + hi->second + " at " + std::to_string(hi->first) +
                      " fps); unit selection needs one rate: build the model from one session");
    std::vector<double> r;
    for (const auto& x : rates) r.push_back(x.first);
    std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
    db.fps = std::round(r[r.size() / 2] * 1000) / 1000;  // 25, 29.97, 30 ...
  }
  db.featureCount = static_cast<int>(w.size());
  for (size_t i = 0; i < lf.rows.size(); ++i) {
    const auto wh = where.find(lf.frameIds[i]);
    if (wh == where.end())
      throw DataError("the model's features name frame " + std::to_string(lf.frameIds[i]) + ", which it does not hold",
                      ErrorContext::inFile(model.dir()));
    db.frameId.push_back(lf.frameIds[i]);
    db.sequence.push_back(wh->second.sequence);
    db.frame.push_back(wh->second.frame);
    db.phoneme.push_back(static_cast<uint8_t>(index(lf.phonemes[i])));
    db.opening.push_back(wh->second.opening);
    std::vector<float> v = weightedFeatures(lf.rows[i], w);
    db.features.insert(db.features.end(), v.begin(), v.end());
  }
  db.distances = model.visemeDistanceMatrix();
  db.buildLookup(model.statistics().visemeLevel);
  // The acoustics: each entry's frame and kAcousticReach recorded frames either side.
  const std::map<int64_t, std::vector<float>> sound = model.acoustics();
  if (!sound.empty()) {
    constexpr int C = kAcousticCoefficients, R = kAcousticReach;
    // Each sequence's cepstra by frame number (null where a frame has none).
    std::vector<std::vector<const std::vector<float>*>> at(db.sequenceNames.size());
    for (const auto& [id, v] : sound) {
      auto w = where.find(id);
      if (w == where.end() || v.size() != static_cast<size_t>(C) || w->second.frame < 0) continue;
      auto& s = at[static_cast<size_t>(w->second.sequence)];
      if (s.size() <= static_cast<size_t>(w->second.frame)) s.resize(static_cast<size_t>(w->second.frame) + 1);
      s[static_cast<size_t>(w->second.frame)] = &v;
    }
    auto soundAt = [&](int32_t sequence, int64_t frame) -> const std::vector<float>* {
      const auto& s = at[static_cast<size_t>(sequence)];
      return frame >= 0 && frame < static_cast<int64_t>(s.size()) ? s[static_cast<size_t>(frame)] : nullptr;
    };
    // Standardized per coefficient over the entries' own frames.
    std::array<double, C> sum{}, sq{};
    int n = 0;
    for (size_t e = 0; e < db.size(); ++e) {
      const std::vector<float>* v = soundAt(db.sequence[e], db.frame[e]);
      if (!v) continue;
      for (int c = 0; c < C; ++c) sum[c] += (*v)[c], sq[c] += (*v)[c] * (*v)[c];
      ++n;
    }
    if (n > 1) {
      for (int c = 0; c < C; ++c) {
        db.acousticMean[c] = static_cast<float>(sum[c] / n);
        db.acousticScale[c] =
            static_cast<float>(1.0 / std::max(1e-6, std::sqrt(std::max(0.0, sq[c] / n - sum[c] * sum[c] / n / n))));
      }
      db.acoustics.assign(db.size() * kAcousticDims, NAN);
      for (size_t e = 0; e < db.size(); ++e) {
        if (!soundAt(db.sequence[e], db.frame[e])) continue;
        float* out = db.acoustics.data() + e * kAcousticDims;
        for (int d = -R; d <= R; ++d) {
          // The nearest frame with sound towards the entry's own (clamped at the sentence's ends).
          const std::vector<float>* v = nullptr;
          for (int k = d; !v; k += d > 0 ? -1 : 1) {
            v = soundAt(db.sequence[e], static_cast<int64_t>(db.frame[e]) + k);
            if (k == 0) break;
          }
          for (int c = 0; c < C; ++c) out[(d + R) * C + c] = ((*v)[c] - db.acousticMean[c]) * db.acousticScale[c];
        }
      }
    }
  }
  return db;
}

std::vector<float> SelectionDatabase::stackAcoustics(const std::vector<AcousticFrame>& frames) const {
  THEAD_ASSERT(hasAcoustics(), "stackAcoustics needs a database with acoustics");
  constexpr int C = kAcousticCoefficients, R = kAcousticReach;
  const int n = static_cast<int>(frames.size());
  std::vector<float> out(frames.size() * kAcousticDims);
  for (int t = 0; t < n; ++t)
    for (int d = -R; d <= R; ++d) {
      const AcousticFrame& f = frames[std::clamp(t + d, 0, n - 1)];
      for (int c = 0; c < C; ++c)
        out[t * kAcousticDims + (d + R) * C + c] = (f[c] - acousticMean[c]) * acousticScale[c];
    }
  return out;
}

namespace {

/// A copy of db's per-database fields with only the sequences `keep` says yes to.
template <typename Keep>
SelectionDatabase filtered(const SelectionDatabase& db, Keep keep) {
  SelectionDatabase out;
  out.featureCount = db.featureCount;
  out.distances = db.distances;
  out.sequenceNames = db.sequenceNames;
  out.fps = db.fps;
  out.acousticMean = db.acousticMean, out.acousticScale = db.acousticScale;
  const size_t k = static_cast<size_t>(db.featureCount);
  for (size_t e = 0; e < db.size(); ++e) {
    if (!keep(db.sequence[e])) continue;
    out.frameId.push_back(db.frameId[e]);
    out.sequence.push_back(db.sequence[e]);
    out.frame.push_back(db.frame[e]);
    out.phoneme.push_back(db.phoneme[e]);
    if (!db.opening.empty()) out.opening.push_back(db.opening[e]);
    if (db.hasAcoustics())
      out.acoustics.insert(
          out.acoustics.end(), db.acoustics.begin() + static_cast<std::ptrdiff_t>(e * SelectionDatabase::kAcousticDims),
          db.acoustics.begin() + static_cast<std::ptrdiff_t>((e + 1) * SelectionDatabase::kAcousticDims));
    out.features.insert(out.features.end(), db.features.begin() + static_cast<std::ptrdiff_t>(e * k),
                        db.features.begin() + static_cast<std::ptrdiff_t>((e + 1) * k));
  }
  out.buildLookup(db.visemeLevel, db.contextNl, db.contextNr);
  return out;
}

}  // namespace

SelectionDatabase SelectionDatabase::without(int32_t seq) const {
  return filtered(*this, [seq](int32_t s) { return s != seq; });
}

SelectionDatabase SelectionDatabase::firstSequences(int count, int32_t except) const {
  // Sequence numbers in order of first appearance; keep the first `count` that are not `except`.
  std::vector<char> kept(sequenceNames.size() + 1, 0);
  int n = 0;
  for (size_t e = 0; e < size() && n < count; ++e) {
    const int32_t s = sequence[e];
    if (s == except || kept[s]) continue;
    kept[s] = 1, ++n;
  }
  return filtered(*this, [&](int32_t s) { return kept[s] != 0; });
}

int32_t SelectionDatabase::sequenceOf(const std::string& sentence) const {
  for (size_t i = 0; i < sequenceNames.size(); ++i)
    if (sequenceNames[i] == sentence) return static_cast<int32_t>(i);
  return -1;
}

}  // namespace thead::core
