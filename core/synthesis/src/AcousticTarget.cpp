// The acoustic target of unit selection (beyond the thesis): a target frame's opening predicted
// from its sound, by the entries of the same phoneme that sounded most alike.
#include <algorithm>
#include <cmath>
#include <utility>

#include "thead/base/Error.h"
#include "thead/synthesis/UnitSelection.h"

#include "Smoothing.h"

namespace thead::core {
namespace {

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
    throw DataError("unit selection: the model stores no acoustics for an acoustic target (thead build-db SESSION -o MODEL --acoustics-only adds them)");
  if (targetAcoustics.size() != target.size() * D)
    throw DataError("unit selection: the target's sound has " + std::to_string(targetAcoustics.size() / D) + " frames, the target " +
                    std::to_string(target.size()));
  const int n = static_cast<int>(target.size());
  // The entries of each phoneme with sound and an opening.
  std::array<std::vector<int32_t>, kPhonemeCount> byPhoneme;
  for (size_t e = 0; e < db.size(); ++e)
    if (std::isfinite(db.acoustics[e * D]) && !db.opening.empty() && std::isfinite(db.opening[e]))
      byPhoneme[db.phoneme[e]].push_back(static_cast<int32_t>(e));
  std::vector<uint8_t> ph(n);
  for (int t = 0; t < n; ++t) ph[t] = static_cast<uint8_t>(index(target[t]));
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
    const std::vector<int32_t>& pool = byPhoneme[ph[t]];
    float heard = NAN;
    if (k > 0 && !pool.empty() && std::isfinite(x[0])) {
      distance.resize(pool.size());
      squaredDistances(x, db.acoustics.data(), pool.data(), pool.size(), distance.data());
      near.clear();
      for (size_t i = 0; i < pool.size(); ++i) near.emplace_back(distance[i], pool[i]);
      const size_t m = std::min(k, near.size());
      std::partial_sort(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(m), near.end());
      double sum = 0;
      for (size_t i = 0; i < m; ++i) sum += db.opening[near[i].second];
      heard = static_cast<float>(sum / m);
    }
    if (std::isfinite(heard) && std::isfinite(context)) raw[t] = share * heard + (1 - share) * context;
    else raw[t] = std::isfinite(heard) ? heard : context;
  }
  // Smoothed 1-2-1 over the known neighbours, as the context-mean trajectory is.
  std::vector<float> out(n, NAN);
  detail::smooth121(raw, out);
  return out;
}

}  // namespace thead::core
