#include "thead/synthesis/UnitSelection.h"

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <string_view>
#include <unordered_map>

#include "thead/base/Error.h"
#include "thead/database/ModelDatabase.h"
#include "thead/phonetics/VisemeHierarchy.h"

#include "Smoothing.h"

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#endif

// The two hot loops are compiled for AVX-512 and AVX2 besides the baseline, the best one chosen
// at run time (GCC function multiversioning); the code is plain loops the compiler vectorizes.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define THEAD_SIMD_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define THEAD_SIMD_CLONES
#endif

namespace thead::core {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kRow = 64;  // padded row of the weighted distance table (kPhonemeCount <= 64)
static_assert(kPhonemeCount <= kRow);

/// Target costs of Eq. 3-2 with the weights folded into the rows: out[k] = sum_i rows[i][ctx[i][k]],
/// summed in position order (every path below gives the same floats). Blocks of candidates stay
/// in the first-level cache while the positions are summed.
constexpr size_t kBlock = 512;

void targetCostsPlain(const uint8_t* __restrict ctx, size_t count, int span, const float* __restrict rows, float* __restrict out) {
  for (size_t b = 0; b < count; b += kBlock) {
    const size_t e = std::min(count, b + kBlock);
    for (size_t k = b; k < e; ++k) out[k] = 0.f;
    for (int i = 0; i < span; ++i) {
      const uint8_t* __restrict c = ctx + static_cast<size_t>(i) * count;
      const float* __restrict row = rows + static_cast<size_t>(i) * kRow;
      for (size_t k = b; k < e; ++k) out[k] += row[c[k]];
    }
  }
}

#if defined(__GNUC__) && defined(__x86_64__)
#define THEAD_HAVE_X86_KERNELS 1
// GCC 12 warns of uninitialized values inside its own AVX-512 intrinsics at -O3 (a false positive).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
/// AVX-512: sixteen table lookups in two permutes (a 48-entry table in three registers).
__attribute__((target("avx512f"))) void targetCostsAvx512(const uint8_t* __restrict ctx, size_t count, int span,
                                                         const float* __restrict rows, float* __restrict out) {
  static_assert(kPhonemeCount <= 48, "the AVX-512 lookup holds 48 phonemes");
  const __m512i bit5 = _mm512_set1_epi32(32);
  size_t b = 0;
  for (; b + 64 <= count; b += 64) {
    __m512 acc[4] = {_mm512_setzero_ps(), _mm512_setzero_ps(), _mm512_setzero_ps(), _mm512_setzero_ps()};
    for (int i = 0; i < span; ++i) {
      const float* row = rows + static_cast<size_t>(i) * kRow;
      const __m512 t0 = _mm512_loadu_ps(row), t1 = _mm512_loadu_ps(row + 16), t2 = _mm512_loadu_ps(row + 32);
      const uint8_t* c = ctx + static_cast<size_t>(i) * count + b;
      for (int q = 0; q < 4; ++q) {
        const __m512i idx = _mm512_cvtepu8_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(c + 16 * q)));
        const __m512 lo = _mm512_permutex2var_ps(t0, idx, t1);
        const __m512 hi = _mm512_permutexvar_ps(idx, t2);
        acc[q] = _mm512_add_ps(acc[q], _mm512_mask_blend_ps(_mm512_test_epi32_mask(idx, bit5), lo, hi));
      }
    }
    for (int q = 0; q < 4; ++q) _mm512_storeu_ps(out + b + 16 * q, acc[q]);
  }
  // The last few: the plain loop over the tail.
  for (size_t k = b; k < count; ++k) out[k] = 0.f;
  for (int i = 0; i < span; ++i) {
    const uint8_t* c = ctx + static_cast<size_t>(i) * count;
    const float* row = rows + static_cast<size_t>(i) * kRow;
    for (size_t k = b; k < count; ++k) out[k] += row[c[k]];
  }
}

/// AVX-512 BW: the target costs in 16-bit fixed point, thirty-two lookups in one permute (a
/// 64-entry table of words in two registers). Each of the span terms is rounded, so a sum is
/// within span / 2 units of the exact cost times the scale.
__attribute__((target("avx512f,avx512bw"))) void quantizedCostsAvx512(const uint8_t* __restrict ctx, size_t count, int span,
                                                                    const uint16_t* __restrict qrows, uint16_t* __restrict out) {
  size_t b = 0;
  for (; b + 128 <= count; b += 128) {
    __m512i acc[4] = {_mm512_setzero_si512(), _mm512_setzero_si512(), _mm512_setzero_si512(), _mm512_setzero_si512()};
    for (int i = 0; i < span; ++i) {
      const uint16_t* row = qrows + static_cast<size_t>(i) * kRow;
      const __m512i lo = _mm512_loadu_si512(row), hi = _mm512_loadu_si512(row + 32);
      const uint8_t* c = ctx + static_cast<size_t>(i) * count + b;
      for (int q = 0; q < 4; ++q) {
        const __m512i idx = _mm512_cvtepu8_epi16(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(c + 32 * q)));
        acc[q] = _mm512_add_epi16(acc[q], _mm512_permutex2var_epi16(lo, idx, hi));
      }
    }
    for (int q = 0; q < 4; ++q) _mm512_storeu_si512(out + b + 32 * q, acc[q]);
  }
  for (size_t k = b; k < count; ++k) {
    unsigned sum = 0;
    for (int i = 0; i < span; ++i) sum += qrows[static_cast<size_t>(i) * kRow + ctx[static_cast<size_t>(i) * count + k]];
    out[k] = static_cast<uint16_t>(sum);
  }
}

/// Positions k with v[k] <= threshold, written to out; returns how many.
__attribute__((target("avx512f,avx512bw"))) size_t atMostU16Avx512(const uint16_t* __restrict v, size_t count, uint16_t threshold,
                                                                 uint32_t* __restrict out) {
  const __m512i t = _mm512_set1_epi16(static_cast<short>(threshold));
  size_t n = 0, k = 0;
  for (; k + 32 <= count; k += 32)
    for (__mmask32 m = _mm512_cmple_epu16_mask(_mm512_loadu_si512(v + k), t); m; m &= m - 1)
      out[n++] = static_cast<uint32_t>(k + static_cast<size_t>(__builtin_ctz(m)));
  for (; k < count; ++k)
    if (v[k] <= threshold) out[n++] = static_cast<uint32_t>(k);
  return n;
}

#pragma GCC diagnostic pop
#endif

using TargetCostKernel = void (*)(const uint8_t*, size_t, int, const float*, float*);

enum class Simd { Plain, Avx512, Avx512Bw };

/// What this processor runs (THEAD_SIMD=plain or avx512 asks for less). An AVX2 gather version
/// was slower than the plain loops on this machine's AMD EPYC and is not kept.
Simd detectedSimd() {
  static const Simd level = [] {
    const char* env = std::getenv("THEAD_SIMD");
    const std::string want = env ? env : "";
#ifdef THEAD_HAVE_X86_KERNELS
    __builtin_cpu_init();
    if (want == "plain" || !__builtin_cpu_supports("avx512f")) return Simd::Plain;
    if (want == "avx512" || !__builtin_cpu_supports("avx512bw")) return Simd::Avx512;
    return Simd::Avx512Bw;
#else
    (void)want;
    return Simd::Plain;
#endif
  }();
  return level;
}

std::atomic<bool> plainOnly{false};  // useSimdKernels(false)

Simd simd() { return plainOnly.load(std::memory_order_relaxed) ? Simd::Plain : detectedSimd(); }
bool haveAvx512Bw() { return simd() == Simd::Avx512Bw; }

TargetCostKernel targetCostKernel() {
#ifdef THEAD_HAVE_X86_KERNELS
  if (simd() != Simd::Plain) return &targetCostsAvx512;
#endif
  return &targetCostsPlain;
}

}  // namespace

const char* unitSelectionKernel() {
  switch (simd()) {
    case Simd::Avx512Bw: return "avx512bw (16-bit screen, exact re-rank)";
    case Simd::Avx512: return "avx512";
    case Simd::Plain: break;
  }
  return "plain";
}

void useSimdKernels(bool yes) { plainOnly.store(!yes, std::memory_order_relaxed); }

namespace {

/// The concatenation cost of Eq. 3-4/3-5 to another sequence from x to `count` feature vectors
/// stored feature-major (cols[c * stride + i]), over k features: wv * f + jump. The Euclidean
/// distance as |x|^2 + |y|^2 - 2 x.y (one multiply-add a feature; yy holds the |y|^2).
THEAD_SIMD_CLONES
void joinCosts(const float* __restrict x, const float* __restrict cols, const float* __restrict yy, size_t count, size_t stride, int k,
               bool block, float norm, float wv, float jump, float* __restrict out) {
  // count is a multiple of 16: sixteen sums stay in registers over all features.
  float xx = 0.f;
  for (int c = 0; c < k; ++c) xx += x[c] * x[c];
  for (size_t i0 = 0; i0 < count; i0 += 16) {
    float acc[16] = {};
    if (block) {
      for (int c = 0; c < k; ++c) {
        const float* __restrict y = cols + static_cast<size_t>(c) * stride + i0;
        for (int i = 0; i < 16; ++i) acc[i] += std::fabs(x[c] - y[i]);
      }
      for (int i = 0; i < 16; ++i) out[i0 + i] = wv * (acc[i] * norm) + jump;
    } else {
      for (int c = 0; c < k; ++c) {
        const float* __restrict y = cols + static_cast<size_t>(c) * stride + i0;
        const float xc = -2.f * x[c];
        for (int i = 0; i < 16; ++i) acc[i] += xc * y[i];
      }
      for (int i = 0; i < 16; ++i) out[i0 + i] = wv * std::sqrt(std::max(0.f, (acc[i] + xx + yy[i0 + i]) * norm)) + jump;
    }
  }
}

/// The first i minimizing acc[i] + w * cc[i] (count if none is finite); its value in best.
THEAD_SIMD_CLONES
size_t argminPlus(const float* __restrict acc, const float* __restrict cc, float w, size_t count, float* __restrict scratch, float& best) {
  float m = kInf;
  for (size_t i = 0; i < count; ++i) {
    scratch[i] = acc[i] + w * cc[i];
    m = std::min(m, scratch[i]);
  }
  best = m;
  if (!(m < kInf)) return count;
  size_t i = 0;
  while (scratch[i] != m) ++i;
  return i;
}

/// The lists of the lookup table for a viseme level and context extents.
std::vector<SelectionDatabase::CandidateList> makeLists(const SelectionDatabase& db, int level, int nl, int nr,
                                                        std::array<int16_t, kPhonemeCount>& listOf, std::vector<uint8_t>& byEntry) {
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
    for (int i = 0; i < span; ++i) byEntry[static_cast<size_t>(e) * span + i] = db.phoneme[std::clamp(e + i - nl, first[e], last[e])];
  for (auto& l : lists) {
    // Groups of equal context, in order of first appearance.
    std::unordered_map<std::string_view, uint32_t> groupOf;
    std::vector<uint32_t> group(l.entries.size());
    std::vector<int32_t> firstOf;
    for (size_t k = 0; k < l.entries.size(); ++k) {
      const std::string_view key(reinterpret_cast<const char*>(byEntry.data()) + static_cast<size_t>(l.entries[k]) * span, span);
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

}  // namespace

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

SelectionDatabase SelectionDatabase::fromModel(const ModelDatabase& model) {
  SelectionDatabase db;
  LabelledFeatures lf = model.labelledFeatures();
  std::vector<FeatureDiscrimination> w = model.featureWeights();
  std::map<int64_t, std::pair<int32_t, int32_t>> where;  // frame id -> (sequence, frame)
  std::map<int64_t, float> openingOf;
  std::map<std::string, int32_t> sequences;
  // Each sentence's frame rate from its frames' times (first and last frame).
  std::map<std::string, std::pair<const ModelFrame*, const ModelFrame*>> span;
  const std::vector<ModelFrame> frames = model.frames();
  for (const auto& f : frames) {
    auto [it, added] = sequences.emplace(f.sentence, static_cast<int32_t>(sequences.size()));
    if (added) db.sequenceNames.push_back(f.sentence);
    where[f.id] = {it->second, static_cast<int32_t>(f.frame)};
    openingOf[f.id] = static_cast<float>(f.openingMm);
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
    auto [seq, fr] = where.at(lf.frameIds[i]);
    db.frameId.push_back(lf.frameIds[i]);
    db.sequence.push_back(seq);
    db.frame.push_back(fr);
    db.phoneme.push_back(static_cast<uint8_t>(index(lf.phonemes[i])));
    db.opening.push_back(openingOf.at(lf.frameIds[i]));
    std::vector<float> v = weightedFeatures(lf.rows[i], w);
    db.features.insert(db.features.end(), v.begin(), v.end());
  }
  db.distances = model.visemeDistanceMatrix();
  db.buildLookup(model.statistics().visemeLevel);
  // The acoustics: each entry's frame and kAcousticReach recorded frames either side.
  const std::map<int64_t, std::vector<float>> sound = model.acoustics();
  if (!sound.empty()) {
    constexpr int C = kAcousticCoefficients, R = kAcousticReach;
    std::map<std::pair<int32_t, int32_t>, const std::vector<float>*> at;  // (sequence, frame) -> cepstra
    for (const auto& [id, v] : sound) {
      auto w = where.find(id);
      if (w != where.end() && v.size() == static_cast<size_t>(C)) at[w->second] = &v;
    }
    // Standardized per coefficient over the entries' own frames.
    std::array<double, C> sum{}, sq{};
    int n = 0;
    for (size_t e = 0; e < db.size(); ++e) {
      auto it = at.find({db.sequence[e], db.frame[e]});
      if (it == at.end()) continue;
      for (int c = 0; c < C; ++c) sum[c] += (*it->second)[c], sq[c] += (*it->second)[c] * (*it->second)[c];
      ++n;
    }
    if (n > 1) {
      for (int c = 0; c < C; ++c) {
        db.acousticMean[c] = static_cast<float>(sum[c] / n);
        db.acousticScale[c] = static_cast<float>(1.0 / std::max(1e-6, std::sqrt(std::max(0.0, sq[c] / n - sum[c] * sum[c] / n / n))));
      }
      db.acoustics.assign(db.size() * kAcousticDims, NAN);
      for (size_t e = 0; e < db.size(); ++e) {
        if (!at.count({db.sequence[e], db.frame[e]})) continue;
        float* out = db.acoustics.data() + e * kAcousticDims;
        for (int d = -R; d <= R; ++d) {
          // The nearest frame with sound towards the entry's own (clamped at the sentence's ends).
          const std::vector<float>* v = nullptr;
          for (int k = d; !v; k += d > 0 ? -1 : 1) {
            auto it = at.find({db.sequence[e], db.frame[e] + k});
            if (it != at.end()) v = it->second;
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
      for (int c = 0; c < C; ++c) out[t * kAcousticDims + (d + R) * C + c] = (f[c] - acousticMean[c]) * acousticScale[c];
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
      out.acoustics.insert(out.acoustics.end(), db.acoustics.begin() + static_cast<std::ptrdiff_t>(e * SelectionDatabase::kAcousticDims),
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

bool SelectionOptions::isValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (nl < 0 || nr < 0 || nl > 100 || nr > 100) return bad("the context extents nl, nr must be 0..100 frames");
  if (!(alpha >= 0)) return bad("alpha must not be negative");
  if (minLen < 1 || maxLen < minLen) return bad("the beam needs 1 <= minlen <= maxlen");
  if (!(minCost >= 0 && maxCost > minCost)) return bad("the beam needs 0 <= mincost < maxcost");
  if (skipFrames < 1) return bad("the skip cost needs p >= 1");
  if (!(skipBase > 0 && skipGrowth > 1)) return bad("the skip costs must start positive and grow (base > 0, growth > 1)");
  if (!(targetWeight >= 0 && concatWeight >= 0 && visualWeight >= 0)) return bad("the cost weights must not be negative");
  if (!(trajectoryWeight >= 0 && acousticTrajectoryWeight >= 0))
    return bad("the trajectory weights must not be negative");
  if (acousticNeighbours < 0 || acousticNeighbours > 1000) return bad("the acoustic neighbours must be 0..1000");
  if (!(acousticShare >= 0 && acousticShare <= 1)) return bad("the acoustic share must be within 0..1");
  if (continuations < 0 || continuations > 1000) return bad("the continuations must be 0..1000");
  if (!(closurePenalty >= 0) || !(closedMm >= 0) || closedCandidates < 0)
    return bad("the closure constraint needs a penalty, a closed opening (mm) and a candidate count that are not negative");
  return true;
}

double SelectionOptions::skipCost(int d, bool sameSequence) const {
  d = std::abs(d);
  if (sameSequence && d == 1) return 0;
  const int i = !sameSequence || d >= skipFrames ? skipFrames : (d == 0 ? 1 : d);  // w_1 for a repeat, w_d for a skip
  return skipBase * std::pow(skipGrowth, i - 1);
}

int SelectionResult::segments() const {
  if (path.empty()) return 0;
  int n = 1;
  for (size_t t = 1; t < path.size(); ++t)
    if (path[t].sequence != path[t - 1].sequence || path[t].frame != path[t - 1].frame + 1) ++n;
  return n;
}

double SelectionResult::averageSegmentLength() const { return path.empty() ? 0 : static_cast<double>(path.size()) / segments(); }

double SelectionResult::averageTargetCost() const {
  if (path.empty()) return 0;
  double s = 0;
  for (const auto& f : path) s += f.targetCost;
  return s / path.size();
}

std::vector<Phoneme> targetPhonemes(const LabelTimeline& timeline, double fps) {
  const Tier* phones = timeline.phones();
  if (!phones) throw DataError("the target has no phoneme tier");
  if (!(fps > 0)) throw DataError("the target frame rate must be positive");
  const double end = timeline.extent.end.count();
  const int n = std::max(1, static_cast<int>(std::ceil(end * fps)));
  std::vector<Phoneme> out(n, Phoneme::Sil);
  for (int t = 0; t < n; ++t) {
    const LabelInterval* iv = phones->intervalAt(Seconds(t / fps));
    if (!iv || isSilenceLabel(iv->text)) continue;
    if (auto p = phonemeFromName(iv->text)) out[t] = *p;
    else if (auto d = splitDiphthong(iv->text)) out[t] = (t / fps < iv->range.center().count()) ? (*d)[0] : (*d)[1];
    else throw DataError("\"" + iv->text + "\" is not a phoneme of the thesis alphabet");
  }
  return out;
}

namespace {

/// Positions k with v[k] <= threshold, written to out (room for count); returns how many.
size_t atMostPlain(const float* __restrict v, size_t count, float threshold, uint32_t* __restrict out) {
  size_t n = 0;
  for (size_t k = 0; k < count; ++k) {
    out[n] = static_cast<uint32_t>(k);
    n += v[k] <= threshold;
  }
  return n;
}

#ifdef THEAD_HAVE_X86_KERNELS
__attribute__((target("avx512f"))) size_t atMostAvx512(const float* __restrict v, size_t count, float threshold, uint32_t* __restrict out) {
  const __m512 t = _mm512_set1_ps(threshold);
  const __m512i step = _mm512_set1_epi32(16);
  __m512i idx = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  size_t n = 0, k = 0;
  for (; k + 16 <= count; k += 16, idx = _mm512_add_epi32(idx, step)) {
    const __mmask16 m = _mm512_cmp_ps_mask(_mm512_loadu_ps(v + k), t, _CMP_LE_OQ);
    _mm512_mask_compressstoreu_epi32(out + n, m, idx);
    n += static_cast<size_t>(__builtin_popcount(m));
  }
  for (; k < count; ++k)
    if (v[k] <= threshold) out[n++] = static_cast<uint32_t>(k);
  return n;
}
#endif

/// The beam of Eq. 3-3 (Fig. 3.4) over a candidate list's costs: the best (cost, entry) pairs,
/// the longest list whose worst cost allows its length. Only the costs under a threshold drawn
/// from a sample of them are sorted (exact: the threshold is dropped when too few pass).
struct Beam {
  struct Node {
    int32_t entry;
    float tc;
  };
  std::vector<Node> pool;
  std::vector<float> sample;
  std::vector<uint32_t> passing;

  void choose(const int32_t* entries, const float* tc, size_t count, const SelectionOptions& o, std::vector<Node>& out) {
    const size_t keep = std::min<size_t>(count, static_cast<size_t>(o.maxLen));
    float threshold = kInf;
    if (count > 4 * keep + 256) {
      const size_t stride = count / 256;
      sample.clear();
      for (size_t k = 0; k < count; k += stride) sample.push_back(tc[k]);
      // Three times the share of the sample that the beam needs, and a few more.
      const size_t q = std::min(sample.size() - 1, (3 * keep * sample.size()) / count + 4);
      std::nth_element(sample.begin(), sample.begin() + static_cast<std::ptrdiff_t>(q), sample.end());
      threshold = sample[q];
    }
    passing.resize(count);
    size_t n = 0;
    for (;;) {
#ifdef THEAD_HAVE_X86_KERNELS
      n = simd() != Simd::Plain ? atMostAvx512(tc, count, threshold, passing.data()) : atMostPlain(tc, count, threshold, passing.data());
#else
      n = atMostPlain(tc, count, threshold, passing.data());
#endif
      if (n >= keep || threshold == kInf) break;
      threshold = kInf;
    }
    pool.resize(n);
    for (size_t i = 0; i < n; ++i) pool[i] = {entries[passing[i]], tc[passing[i]]};
    auto better = [](const Node& a, const Node& b) { return a.tc < b.tc || (a.tc == b.tc && a.entry < b.entry); };
    if (keep < n) std::nth_element(pool.begin(), pool.begin() + static_cast<std::ptrdiff_t>(keep), pool.end(), better);
    std::sort(pool.begin(), pool.begin() + static_cast<std::ptrdiff_t>(keep), better);
    auto allowed = [&](double worst) {
      if (worst <= o.minCost) return static_cast<double>(o.minLen);
      if (worst <= o.maxCost) return (o.maxLen - o.minLen) * (worst - o.minCost) / (o.maxCost - o.minCost) + o.minLen;
      return static_cast<double>(o.maxLen);
    };
    int len = static_cast<int>(keep);
    while (len > std::min<int>(o.minLen, static_cast<int>(keep)) && len > allowed(pool[len - 1].tc)) --len;
    out.insert(out.end(), pool.begin(), pool.begin() + len);
  }
};

/// Buffers of the search, kept from call to call on each thread so that a search allocates
/// nothing once it has run on a sentence as long.
struct Workspace {
  Beam beam;
  std::vector<Beam::Node> nodes, closed;  // the graph's candidates, state after state
  std::vector<size_t> offset;
  std::vector<float> rows, tc, accS, accP, ccS, ccP, cols, cost, raw, yy;
  std::vector<int32_t> backS, backP, prevSeq, prevFrame, screenEntries;
  std::vector<int> window;
  std::vector<uint16_t> qrows, q, sampleQ;
  std::vector<uint32_t> passing;
  std::vector<float> screenTc, kth, groupTc, trajectory, rawTrajectory;
  std::vector<std::pair<float, uint32_t>> best;
  std::vector<std::array<uint32_t, 3>> keys;
};

/// Eq. 3-2 for one candidate from its context (entry-major), summed in position order as the
/// kernels do.
float exactCost(const uint8_t* context, int span, const float* rows) {
  float sum = 0.f;
  for (int i = 0; i < span; ++i) sum += rows[static_cast<size_t>(i) * kRow + context[i]];
  return sum;
}

/// The entries of the groups `which` (all when null) with their group's cost: at most `keep`
/// of each group, its lowest entries -- the beam never needs more of one cost.
void expandGroups(const SelectionDatabase::CandidateList& list, const uint32_t* which, size_t count, const float* groupCost, size_t keep,
                  std::vector<int32_t>& entries, std::vector<float>& costs) {
  entries.clear(), costs.clear();
  for (size_t i = 0; i < count; ++i) {
    const uint32_t g = which ? which[i] : static_cast<uint32_t>(i);
    const uint32_t from = list.groupStart[g], to = std::min<uint32_t>(list.groupStart[g + 1], from + static_cast<uint32_t>(keep));
    for (uint32_t k = from; k < to; ++k) entries.push_back(list.groupEntries[k]), costs.push_back(groupCost[i]);
  }
}

#ifdef THEAD_HAVE_X86_KERNELS
/// The beam of one frame through a screen in 16-bit fixed point: the exact costs of only those
/// groups that can hold one of the best `keep` -- every group left out is provably worse than
/// the keep-th kept entry, so the beam is the one of the exact costs. Appends to nodes.
void screenedBeam(const SelectionDatabase::CandidateList& list, const std::vector<uint8_t>& contextOf, int span,
                  const std::vector<float>& rows, const SelectionOptions& o, Workspace& ws, std::vector<Beam::Node>& nodes) {
  const size_t groups = list.groups();
  const size_t keep = std::min<size_t>(list.entries.size(), static_cast<size_t>(o.maxLen));
  float sumMax = 0.f;
  for (int i = 0; i < span; ++i) sumMax += *std::max_element(rows.begin() + i * kRow, rows.begin() + i * kRow + kPhonemeCount);
  const float scale = sumMax > 0 ? 65000.f / sumMax : 1.f;
  ws.qrows.assign(static_cast<size_t>(span) * kRow, 0);
  for (int i = 0; i < span; ++i)
    for (int q = 0; q < kPhonemeCount; ++q)
      ws.qrows[static_cast<size_t>(i) * kRow + q] = static_cast<uint16_t>(std::lrint(rows[static_cast<size_t>(i) * kRow + q] * scale));
  ws.q.resize(groups);
  quantizedCostsAvx512(list.contexts.data(), groups, span, ws.qrows.data(), ws.q.data());
  const float slack = (0.5f * static_cast<float>(span) + 1.f) / scale;  // rounding, and float error
  // A first threshold from a sample: twice the share the beam needs, and a few more.
  ws.sampleQ.clear();
  for (size_t k = 0; k < groups; k += groups / 256) ws.sampleQ.push_back(ws.q[k]);
  const size_t at = std::min(ws.sampleQ.size() - 1, (2 * keep * ws.sampleQ.size()) / groups + 4);
  std::nth_element(ws.sampleQ.begin(), ws.sampleQ.begin() + static_cast<std::ptrdiff_t>(at), ws.sampleQ.end());
  unsigned threshold = ws.sampleQ[at];
  ws.passing.resize(groups);
  for (;;) {
    const size_t n = atMostU16Avx512(ws.q.data(), groups, static_cast<uint16_t>(threshold), ws.passing.data());
    // Exact costs of the passing groups, eight at a time (independent sums, each in position order).
    ws.groupTc.resize(n);
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
      const uint8_t* c[8];
      float acc[8] = {};
      for (int j = 0; j < 8; ++j) c[j] = contextOf.data() + static_cast<size_t>(list.groupEntries[list.groupStart[ws.passing[i + j]]]) * span;
      for (int pos = 0; pos < span; ++pos)
        for (int j = 0; j < 8; ++j) acc[j] += rows[static_cast<size_t>(pos) * kRow + c[j][pos]];
      std::copy_n(acc, 8, ws.groupTc.data() + i);
    }
    for (; i < n; ++i)
      ws.groupTc[i] = exactCost(contextOf.data() + static_cast<size_t>(list.groupEntries[list.groupStart[ws.passing[i]]]) * span, span, rows.data());
    expandGroups(list, ws.passing.data(), n, ws.groupTc.data(), keep, ws.screenEntries, ws.screenTc);
    if (ws.screenEntries.size() < keep && threshold < 65535) {
      threshold = 65535;
      continue;
    }
    ws.kth.assign(ws.screenTc.begin(), ws.screenTc.end());
    std::nth_element(ws.kth.begin(), ws.kth.begin() + static_cast<std::ptrdiff_t>(keep - 1), ws.kth.end());
    const float kth = ws.kth[keep - 1];
    // Groups left out cost at least (threshold + 1) / scale - slack: more than the kept kth?
    if (threshold >= 65535 || kth < (static_cast<float>(threshold) + 1.f) / scale - slack) break;
    threshold = static_cast<unsigned>(std::min(65535.f, std::ceil((kth + slack) * scale)));
  }
  ws.beam.choose(ws.screenEntries.data(), ws.screenTc.data(), ws.screenEntries.size(), o, nodes);
}
#endif

}  // namespace

SelectionResult selectUnits(const SelectionDatabase& db, const std::vector<Phoneme>& target, const SelectionOptions& o,
                            const std::vector<float>* openingTarget) {
  std::string why;
  if (!o.isValid(&why)) throw DataError("unit selection: " + why);
  if (db.size() == 0) throw DataError("unit selection: the database has no samples");
  if (db.lists.empty()) throw DataError("unit selection: the lookup table is missing (buildLookup)");
  SelectionResult result;
  const int n = static_cast<int>(target.size());
  if (n == 0) return result;
  const int span = o.nl + o.nr + 1;
  std::vector<float> w(span);
  double wsum = 0;
  for (int i = -o.nl; i <= o.nr; ++i) wsum += (w[i + o.nl] = static_cast<float>(std::exp(-o.alpha * std::abs(i))));
  for (float& x : w) x = static_cast<float>(x / wsum);
  // The lists laid out for these extents (the database's own for the default ones).
  std::array<int16_t, kPhonemeCount> ownListOf{};
  std::vector<SelectionDatabase::CandidateList> ownLists;
  std::vector<uint8_t> ownContexts;
  if (db.contextNl != o.nl || db.contextNr != o.nr) ownLists = makeLists(db, db.visemeLevel, o.nl, o.nr, ownListOf, ownContexts);
  const auto& lists = ownLists.empty() ? db.lists : ownLists;
  const std::vector<uint8_t>& contextOf = ownLists.empty() ? db.contexts : ownContexts;
  const auto& listOf = ownLists.empty() ? db.listOf : ownListOf;

  // Closure windows: each run of m, b, p with one frame either side (overlapping ones merged).
  const bool closures = o.closurePenalty > 0 &&
                        std::any_of(db.opening.begin(), db.opening.end(), [](float x) { return std::isfinite(x); });
  thread_local Workspace ws;
  std::vector<int>& window = ws.window;
  window.assign(n, -1);
  if (closures) {
    int id = -1, lastEnd = -10;
    for (int t = 0; t < n;) {
      if (!isBilabial(target[t])) {
        ++t;
        continue;
      }
      int e = t;
      while (e + 1 < n && isBilabial(target[e + 1])) ++e;
      const int a = std::max(0, t - 1), b = std::min(n - 1, e + 1);
      if (a > lastEnd) ++id;
      for (int k = a; k <= b; ++k) window[k] = id;
      lastEnd = b;
      t = e + 1;
    }
    result.closureWindows = id + 1;
  }
  auto isClosed = [&](int32_t e) { return closures && db.opening[e] <= o.closedMm; };

  // The graph: per frame the beam of candidates with their target costs (Eq. 3-2, 3-3).
  using Node = Beam::Node;
  std::vector<Node>& nodes = ws.nodes;
  std::vector<size_t>& offset = ws.offset;
  nodes.clear();
  offset.assign(n + 1, 0);
  std::vector<float>& rows = ws.rows;
  rows.assign(static_cast<size_t>(span) * kRow, 0.f);
  std::vector<float>& tc = ws.tc;
  std::vector<std::vector<int>> closedOfList(closures ? lists.size() : 0);
  std::vector<char> closedListed(lists.size(), 0);
  const TargetCostKernel targetCost = targetCostKernel();
  auto state = [&](int t) { return nodes.data() + offset[t]; };
  auto stateSize = [&](int t) { return offset[t + 1] - offset[t]; };

  // Viterbi (Eq. 3-7): acc(t, j) = WTC TC(j) + min_i [acc(t-1, i) + WCC CC(j, i)], in two layers
  // inside closure windows: "closed seen" (S) and "still open" (P); a window left open costs the
  // penalty. Back pointers keep (previous node << 1 | its layer).
  const int k = db.featureCount;
  const float norm = k ? 1.f / static_cast<float>(k) : 0.f;
  std::vector<float> skipTable(o.skipFrames + 1);
  for (int d = 0; d <= o.skipFrames; ++d) skipTable[d] = static_cast<float>(o.skipCost(d, d < o.skipFrames));
  std::vector<float>&accS = ws.accS, &accP = ws.accP, &ccS = ws.ccS, &ccP = ws.ccP;
  std::vector<int32_t>&backS = ws.backS, &backP = ws.backP;
  accS.clear(), accP.clear(), ccS.clear(), ccP.clear(), backS.clear(), backP.clear();
  const float penalty = static_cast<float>(o.closurePenalty);
  // The target trajectory of the opening (beyond the thesis): each node pays for its distance.
  std::vector<float>& trajectory = ws.trajectory;
  trajectory.assign(n, NAN);
  const double trajectoryWeight = openingTarget ? o.acousticTrajectoryWeight : o.trajectoryWeight;
  const bool followTrajectory = trajectoryWeight > 0 && !db.opening.empty();
  if (followTrajectory && openingTarget) {
    if (openingTarget->size() != static_cast<size_t>(n))
      throw DataError("unit selection: the opening target has " + std::to_string(openingTarget->size()) + " frames, the target " +
                      std::to_string(n));
    trajectory = *openingTarget;
  } else if (followTrajectory) {
    std::vector<uint8_t> ph(n);
    for (int t = 0; t < n; ++t) ph[t] = static_cast<uint8_t>(index(target[t]));
    std::vector<std::array<uint32_t, 3>>& keys = ws.keys;
    keys.clear();
    contextKeys(ph.data(), ph.size(), keys);
    std::vector<float>& raw = ws.rawTrajectory;
    raw.resize(n);
    for (int t = 0; t < n; ++t) {
      int level = -1;
      const float m = db.meanOpening(keys[t], &level);
      raw[t] = level == 0 ? m : NAN;
    }
    // Smoothed (1-2-1 over the known neighbours): the means jump where the context key changes.
    detail::smooth121(raw, trajectory);
  }
  const float wtr = static_cast<float>(trajectoryWeight);
  // Continuations of another viseme class than the target's only where the search follows an
  // opening target (SelectionOptions::continuations).
  const bool acrossClasses = followTrajectory && openingTarget;
  auto offTrajectory = [&](int t, int32_t e) {
    if (!followTrajectory || !std::isfinite(trajectory[t]) || !std::isfinite(db.opening[e])) return 0.f;
    return wtr * std::abs(db.opening[e] - trajectory[t]);
  };
  std::vector<float>&cols = ws.cols, &cost = ws.cost, &raw = ws.raw, &yy = ws.yy;
  std::vector<int32_t>&prevSeq = ws.prevSeq, &prevFrame = ws.prevFrame;
  const float wcc = static_cast<float>(o.concatWeight), wv = static_cast<float>(o.visualWeight), wtc = static_cast<float>(o.targetWeight);
  // Frame by frame: the state's candidates (the beam, the closed samples at an m, b, p, the
  // continuations of the best paths so far), then its Viterbi step.
  for (int t = 0; t < n; ++t) {
    {  // The state's candidates.
      // The rows of M for the target's context, weighted: TC = sum_i rows_i[U(u+i)].
      for (int i = 0; i < span; ++i) {
        const int tt = t + i - o.nl;
        const Phoneme p = (tt < 0 || tt >= n) ? Phoneme::Sil : target[tt];
        const auto& d = db.distances.d[index(p)];
        for (int q = 0; q < kPhonemeCount; ++q) rows[static_cast<size_t>(i) * kRow + q] = w[i] * d[q];
      }
      const int li = listOf[index(target[t])];
      const auto& list = lists[li];
      const size_t count = list.entries.size();
      const size_t keep = std::min<size_t>(count, static_cast<size_t>(o.maxLen));
      auto exactTc = [&](size_t k) {
        return exactCost(contextOf.data() + static_cast<size_t>(list.entries[k]) * span, span, rows.data());
      };
#ifdef THEAD_HAVE_X86_KERNELS
      if (haveAvx512Bw() && list.groups() > 4 * keep + 256) {
        screenedBeam(list, contextOf, span, rows, o, ws, nodes);
      } else
#endif
      {
        tc.resize(list.groups());
        targetCost(list.contexts.data(), list.groups(), span, rows.data(), tc.data());
        expandGroups(list, nullptr, list.groups(), tc.data(), keep, ws.screenEntries, ws.screenTc);
        ws.beam.choose(ws.screenEntries.data(), ws.screenTc.data(), ws.screenEntries.size(), o, nodes);
      }
      // At an m, b, p the best closed samples join the beam.
      if (closures && isBilabial(target[t]) && o.closedCandidates > 0) {
        if (!closedListed[li]) {
          for (size_t k = 0; k < list.entries.size(); ++k)
            if (isClosed(list.entries[k])) closedOfList[li].push_back(static_cast<int>(k));
          closedListed[li] = 1;
        }
        std::vector<Node>& closed = ws.closed;
        closed.clear();
        for (int k : closedOfList[li]) closed.push_back({list.entries[k], exactTc(static_cast<size_t>(k))});
        const size_t c = std::min<size_t>(closed.size(), static_cast<size_t>(o.closedCandidates));
        std::partial_sort(
            closed.begin(), closed.begin() + static_cast<std::ptrdiff_t>(c), closed.end(),
            [](const Node& a, const Node& b) { return a.tc < b.tc || (a.tc == b.tc && a.entry < b.entry); });
        for (size_t k = 0; k < c; ++k)
          if (std::none_of(nodes.begin() + static_cast<std::ptrdiff_t>(offset[t]), nodes.end(),
                           [&](const Node& x) { return x.entry == closed[k].entry; }))
            nodes.push_back(closed[k]);
      }
      // Beyond the thesis: the recorded successors of the best partial paths so far join the
      // beam, so that a segment that follows the target can go on past the frames where its
      // sample left the beam of Eq. 3-3 (SelectionOptions::continuations).
      if (t > 0 && o.continuations > 0) {
        const size_t p0 = offset[t - 1], np = offset[t] - p0;
        std::vector<std::pair<float, uint32_t>>& best = ws.best;
        best.clear();
        for (size_t i = 0; i < np; ++i)
          if (const float a = std::min(accS[p0 + i], accP[p0 + i]); a < kInf)
            best.emplace_back(a, static_cast<uint32_t>(i));
        const size_t m = std::min(best.size(), static_cast<size_t>(o.continuations));
        std::partial_sort(best.begin(), best.begin() + static_cast<std::ptrdiff_t>(m), best.end());
        const size_t beamEnd = nodes.size();
        for (size_t i = 0; i < m; ++i) {
          const int32_t e = nodes[p0 + best[i].second].entry + 1;
          if (static_cast<size_t>(e) >= db.size() || db.sequence[e] != db.sequence[e - 1] ||
              db.frame[e] != db.frame[e - 1] + 1)
            continue;
          if (!acrossClasses && listOf[db.phoneme[e]] != li) continue;
          if (std::any_of(nodes.begin() + static_cast<std::ptrdiff_t>(offset[t]),
                          nodes.begin() + static_cast<std::ptrdiff_t>(beamEnd),
                          [&](const Node& x) { return x.entry == e; }))
            continue;
          nodes.push_back({e, exactCost(contextOf.data() + static_cast<size_t>(e) * span, span, rows.data())});
        }
      }
    }
    offset[t + 1] = nodes.size();
    accS.resize(nodes.size(), kInf), accP.resize(nodes.size(), kInf), ccS.resize(nodes.size(), 0.f),
        ccP.resize(nodes.size(), 0.f);
    backS.resize(nodes.size(), -1), backP.resize(nodes.size(), -1);
    if (t == 0) {  // The first state: its own costs.
      for (size_t j = 0; j < stateSize(0); ++j) {
        const float c = wtc * state(0)[j].tc + offTrajectory(0, state(0)[j].entry);
        if (window[0] >= 0 && !isClosed(state(0)[j].entry))
          accP[j] = c;
        else
          accS[j] = c;
      }
      continue;
    }
    {  // The Viterbi step into this state.
      const Node* cur = state(t);
      const Node* prev = state(t - 1);
      const size_t nc = stateSize(t), np = stateSize(t - 1), stride = (np + 15) / 16 * 16;
      // The previous state's features, feature-major, and where its samples were recorded.
      cols.assign(static_cast<size_t>(k) * stride, 0.f);
      prevSeq.resize(np), prevFrame.resize(np);
      for (size_t i = 0; i < np; ++i) {
        const float* f = db.features.data() + static_cast<size_t>(prev[i].entry) * k;
        for (int c = 0; c < k; ++c) cols[static_cast<size_t>(c) * stride + i] = f[c];
        prevSeq[i] = db.sequence[prev[i].entry], prevFrame[i] = db.frame[prev[i].entry];
      }
      yy.assign(stride, 0.f);
      for (int c = 0; c < k; ++c)
        for (size_t i = 0; i < np; ++i)
          yy[i] += cols[static_cast<size_t>(c) * stride + i] * cols[static_cast<size_t>(c) * stride + i];
      cost.resize(stride), raw.resize(stride);
      const size_t p0 = offset[t - 1], c0 = offset[t];
      const bool prevPending =
          std::any_of(accP.begin() + static_cast<std::ptrdiff_t>(p0),
                      accP.begin() + static_cast<std::ptrdiff_t>(offset[t]), [](float x) { return x < kInf; });
      const bool enter = window[t] >= 0 && window[t] != window[t - 1];
      const bool leave = window[t - 1] >= 0 && window[t] != window[t - 1];
      for (size_t j = 0; j < nc; ++j) {
        const int32_t u = cur[j].entry;
        // Visual distances from this candidate to every one of the previous state (Eq. 3-4/3-5),
        // as costs to another sequence; then the few of the same sequence get their skip cost.
        joinCosts(db.features.data() + static_cast<size_t>(u) * k, cols.data(), yy.data(), stride, stride, k,
                  o.distance == VisualDistance::Block, norm, wv, skipTable[o.skipFrames],
                  raw.data());  // over the padded width: no remainder loop
        const int32_t su = db.sequence[u], fu = db.frame[u];
        for (size_t i = 0; i < np; ++i) {
          if (prevSeq[i] != su) continue;
          const int d = std::abs(fu - prevFrame[i]);
          // A recorded successor joins for free: the frames were recorded one after the other, so
          // they are smooth whatever the features say (the reason of the skip cost, §3.3.3).
          if (fu == prevFrame[i] + 1)
            raw[i] = 0.f;
          else if (d < o.skipFrames)
            raw[i] += skipTable[d] - skipTable[o.skipFrames];
        }
        // Best predecessor in each layer.
        float bestS = kInf, bestP = kInf;
        int32_t argS = -1, argP = -1;
        float ccBestS = 0, ccBestP = 0;
        if (const size_t i = argminPlus(accS.data() + p0, raw.data(), wcc, np, cost.data(), bestS); i < np)
          argS = static_cast<int32_t>(i << 1), ccBestS = raw[i];
        if (prevPending)
          if (const size_t i = argminPlus(accP.data() + p0, raw.data(), wcc, np, cost.data(), bestP); i < np)
            argP = static_cast<int32_t>(i << 1 | 1), ccBestP = raw[i];
        const float own = wtc * cur[j].tc + offTrajectory(t, u);
        const bool closedHere = isClosed(u);
        float s = kInf, pnd = kInf;
        int32_t bs = -1, bp = -1;
        float cs = 0, cp = 0;
        auto takeS = [&](float c, int32_t arg, float cc) {
          if (arg >= 0 && c < s) s = c, bs = arg, cs = cc;
        };
        auto takeP = [&](float c, int32_t arg, float cc) {
          if (arg >= 0 && c < pnd) pnd = c, bp = arg, cp = cc;
        };
        if (window[t] < 0 || enter) {
          // A fresh start: whatever came before is settled (an open window pays on leaving).
          const float fromP = leave ? bestP + penalty : kInf;
          const bool pWins = fromP < bestS;
          const float base = pWins ? fromP : bestS;
          const int32_t arg = pWins ? argP : argS;
          const float cc = pWins ? ccBestP : ccBestS;
          if (window[t] >= 0 && !closedHere)
            takeP(base, arg, cc);
          else
            takeS(base, arg, cc);
        } else {
          takeS(bestS, argS, ccBestS);
          if (closedHere)
            takeS(bestP, argP, ccBestP);
          else
            takeP(bestP, argP, ccBestP);
        }
        accS[c0 + j] = s < kInf ? s + own : kInf;
        accP[c0 + j] = pnd < kInf ? pnd + own : kInf;
        backS[c0 + j] = bs, backP[c0 + j] = bp;
        ccS[c0 + j] = cs, ccP[c0 + j] = cp;
      }
    }
  }
  result.graphNodes = static_cast<int64_t>(nodes.size());

  // The best end (an open last window pays), then backtrack.
  const size_t e0 = offset[n - 1];
  float best = kInf;
  int32_t arg = 0;
  for (size_t j = 0; j < stateSize(n - 1); ++j) {
    if (accS[e0 + j] < best) best = accS[e0 + j], arg = static_cast<int32_t>(j << 1);
    if (accP[e0 + j] + penalty < best) best = accP[e0 + j] + penalty, arg = static_cast<int32_t>(j << 1 | 1);
  }
  result.totalCost = best;
  result.path.resize(n);
  for (int t = n - 1; t >= 0; --t) {
    const size_t j = static_cast<size_t>(arg >> 1);
    const bool pending = arg & 1;
    SelectedFrame& f = result.path[t];
    f.entry = state(t)[j].entry;
    f.sequence = db.sequence[f.entry];
    f.frame = db.frame[f.entry];
    f.target = target[t];
    f.targetCost = state(t)[j].tc;
    f.concatCost = pending ? ccP[offset[t] + j] : ccS[offset[t] + j];
    f.accumulated = pending ? accP[offset[t] + j] : accS[offset[t] + j];
    arg = pending ? backP[offset[t] + j] : backS[offset[t] + j];
  }
  // Which windows the path passed open.
  for (int t = 0; t < n;) {
    if (window[t] < 0) {
      ++t;
      continue;
    }
    int e = t;
    bool hit = false;
    for (; e < n && window[e] == window[t]; ++e) hit = hit || isClosed(result.path[e].entry);
    if (!hit) result.missedClosures.push_back(t);
    t = e;
  }
  return result;
}

}  // namespace thead::core
