// The acoustic target of unit selection (beyond the thesis): a target frame's opening predicted
// from its sound, by the entries of the same phoneme that sounded most alike.
#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <utility>

#include "Smoothing.h"
#include "thead/base/Error.h"
#include "thead/synthesis/UnitSelection.h"

namespace thead::core {
namespace {

/// A silence frame's neighbours come from the silences between the same two phonemes where the
/// database has at least this many such frames (before "b" the talent may breathe through his
/// mouth, before "s" less), else from all silence.
constexpr size_t kSilenceContextPool = 50;
/// ... and pay this much per squared frame that their place in their silence differs from the
/// target's (frames since it began, frames until it ends, each counted up to kRunCap), against
/// the sound's squared distance (kAcousticDims standardized values: about 130 between two
/// frames drawn at random). Where a silence is, the sound hardly says (the mouth opens a few
/// frames before speech, and closes slowly after it).
constexpr float kRunPositionWeight = 1.f;
constexpr int kRunCap = 12;
/// The neighbours' weights: exp(-(d - d1) / (kKernelWidth (dK - d1))) for the squared distance
/// d of each, d1 the nearest's and dK the farthest's.
constexpr double kKernelWidth = 0.5;

/// Where a frame lies in its run of one phoneme, and the phonemes around the run.
struct RunPlace {
  int since = 0, until = 0;       ///< frames since the run began, until it ends (capped at kRunCap)
  int before = 255, after = 255;  ///< the phoneme before and after the run (255: none)
};

/// The run places of `count` frames; runs end where the phoneme or the sequence changes
/// (sequence may be null: one sequence).
void runPlaces(const uint8_t* phoneme, const int32_t* sequence, size_t count, std::vector<RunPlace>& out) {
  out.assign(count, RunPlace{});
  auto same = [&](size_t a, size_t b) { return !sequence || sequence[a] == sequence[b]; };
  for (size_t i = 0; i < count;) {
    size_t j = i;
    while (j + 1 < count && phoneme[j + 1] == phoneme[i] && same(j + 1, i)) ++j;
    const int before = i > 0 && same(i - 1, i) ? phoneme[i - 1] : 255;
    const int after = j + 1 < count && same(j + 1, i) ? phoneme[j + 1] : 255;
    for (size_t k = i; k <= j; ++k)
      out[k] = {std::min(static_cast<int>(k - i), kRunCap), std::min(static_cast<int>(j - k), kRunCap), before, after};
    i = j + 1;
  }
}

uint32_t runKey(const RunPlace& r) { return static_cast<uint32_t>(r.before) << 8 | static_cast<uint32_t>(r.after); }

/// The squared distances of x to the sound vectors of `count` entries, each summed in eight
/// independent lanes (vector registers, no sum reordered) and then the rest.
void squaredDistances(const float* x, const float* data, const int32_t* entries, size_t count, float* out) {
  constexpr int D = SelectionDatabase::kAcousticDims, L = 8;
  for (size_t k = 0; k < count; ++k) {
    const float* y = data + static_cast<size_t>(entries[k]) * D;
    float lane[L] = {};
    int i = 0;
    for (; i + L <= D; i += L)
      for (int j = 0; j < L; ++j) lane[j] += (x[i + j] - y[i + j]) * (x[i + j] - y[i + j]);
    float d = 0;
    for (int j = 0; j < L; ++j) d += lane[j];
    for (; i < D; ++i) d += (x[i] - y[i]) * (x[i] - y[i]);
    out[k] = d;
  }
}

}  // namespace

std::vector<float> acousticOpeningTarget(const SelectionDatabase& db, const std::vector<Phoneme>& target,
                                         const std::vector<float>& targetAcoustics, const SelectionOptions& o) {
  constexpr int D = SelectionDatabase::kAcousticDims;
  if (!db.hasAcoustics())
    throw DataError(
        "unit selection: the model stores no acoustics for an acoustic target (thead build-db SESSION -o MODEL "
        "--acoustics-only adds them)");
  if (targetAcoustics.size() != target.size() * D)
    throw DataError("unit selection: the target's sound has " + std::to_string(targetAcoustics.size() / D) +
                    " frames, the target " + std::to_string(target.size()));
  const int n = static_cast<int>(target.size());
  const uint8_t sil = static_cast<uint8_t>(index(Phoneme::Sil));
  // The entries of each phoneme with sound and an opening; the silences also by their neighbours.
  std::vector<RunPlace> entryPlace, targetPlace;
  runPlaces(db.phoneme.data(), db.sequence.data(), db.size(), entryPlace);
  std::array<std::vector<int32_t>, kPhonemeCount> byPhoneme;
  std::unordered_map<uint32_t, std::vector<int32_t>> silenceBetween;
  for (size_t e = 0; e < db.size(); ++e)
    if (std::isfinite(db.acoustics[e * D]) && !db.opening.empty() && std::isfinite(db.opening[e])) {
      byPhoneme[db.phoneme[e]].push_back(static_cast<int32_t>(e));
      if (db.phoneme[e] == sil) silenceBetween[runKey(entryPlace[e])].push_back(static_cast<int32_t>(e));
    }
  std::vector<uint8_t> ph(n);
  for (int t = 0; t < n; ++t) ph[t] = static_cast<uint8_t>(index(target[t]));
  runPlaces(ph.data(), nullptr, ph.size(), targetPlace);
  std::vector<std::array<uint32_t, 3>> keys;
  contextKeys(ph.data(), ph.size(), keys);
  const size_t k = static_cast<size_t>(o.acousticNeighbours);
  const float share = static_cast<float>(o.acousticShare);
  std::vector<std::pair<float, int32_t>> near;
  std::vector<float> distance;
  std::vector<float> raw(n, NAN);
  // Frame by frame in phoneme order: each phoneme's entries are read once while in cache.
  std::vector<int> order(n);
  for (int t = 0; t < n; ++t) order[t] = t;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return ph[a] < ph[b]; });
  for (int t : order) {
    const float context = db.meanOpening(keys[t]);
    const float* x = targetAcoustics.data() + static_cast<size_t>(t) * D;
    const bool silence = ph[t] == sil;
    const std::vector<int32_t>* pool = &byPhoneme[ph[t]];
    if (silence)
      if (auto it = silenceBetween.find(runKey(targetPlace[t]));
          it != silenceBetween.end() && it->second.size() >= kSilenceContextPool)
        pool = &it->second;
    float heard = NAN;
    if (k > 0 && !pool->empty() && std::isfinite(x[0])) {
      distance.resize(pool->size());
      squaredDistances(x, db.acoustics.data(), pool->data(), pool->size(), distance.data());
      if (silence) {
        const RunPlace& p = targetPlace[t];
        for (size_t i = 0; i < pool->size(); ++i) {
          const RunPlace& q = entryPlace[(*pool)[i]];
          const int a = q.since - p.since, b = q.until - p.until;
          distance[i] += kRunPositionWeight * static_cast<float>(a * a + b * b);
        }
      }
      near.clear();
      for (size_t i = 0; i < pool->size(); ++i) near.emplace_back(distance[i], (*pool)[i]);
      const size_t m = std::min(k, near.size());
      std::partial_sort(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(m), near.end());
      const double nearest = near[0].first, width = kKernelWidth * (near[m - 1].first - nearest) + 1e-6;
      double sum = 0, weights = 0;
      for (size_t i = 0; i < m; ++i) {
        const double w = std::exp(-(near[i].first - nearest) / width);
        sum += w * db.opening[near[i].second], weights += w;
      }
      heard = static_cast<float>(sum / weights);
    }
    if (std::isfinite(heard) && std::isfinite(context))
      raw[t] = share * heard + (1 - share) * context;
    else
      raw[t] = std::isfinite(heard) ? heard : context;
  }
  // Smoothed 1-2-1 over the known neighbours, as the context-mean trajectory is.
  std::vector<float> out(n, NAN);
  detail::smooth121(raw, out);
  return out;
}

}  // namespace thead::core
