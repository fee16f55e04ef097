#include "SelectionKernels.h"

#include <algorithm>
#include <cmath>

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#endif

namespace thead::core::detail {
namespace {

/// Target costs of Eq. 3-2 with the weights folded into the rows: out[k] = sum_i rows[i][ctx[i][k]],
/// summed in position order (every path below gives the same floats). Blocks of candidates stay
/// in the first-level cache while the positions are summed.
constexpr size_t kBlock = 512;

void targetCostsPlain(const uint8_t* __restrict ctx, size_t count, int span, const float* __restrict rows,
                      float* __restrict out) {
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
__attribute__((target("avx512f"))) size_t atMostAvx512(const float* __restrict v, size_t count, float threshold,
                                                       uint32_t* __restrict out) {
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

}  // namespace

#ifdef THEAD_HAVE_X86_KERNELS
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
__attribute__((target("avx512f,avx512bw"))) void quantizedCostsAvx512(const uint8_t* __restrict ctx, size_t count,
                                                                      int span, const uint16_t* __restrict qrows,
                                                                      uint16_t* __restrict out) {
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
    for (int i = 0; i < span; ++i)
      sum += qrows[static_cast<size_t>(i) * kRow + ctx[static_cast<size_t>(i) * count + k]];
    out[k] = static_cast<uint16_t>(sum);
  }
}

/// Positions k with v[k] <= threshold, written to out; returns how many.
__attribute__((target("avx512f,avx512bw"))) size_t atMostU16Avx512(const uint16_t* __restrict v, size_t count,
                                                                   uint16_t threshold, uint32_t* __restrict out) {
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

Simd simdFor(SelectionKernels requested) {
  // What this processor runs. An AVX2 gather version was slower than the plain loops on this
  // machine's AMD EPYC and is not kept.
  static const Simd detected = [] {
#ifdef THEAD_HAVE_X86_KERNELS
    __builtin_cpu_init();
    if (!__builtin_cpu_supports("avx512f")) return Simd::Plain;
    if (!__builtin_cpu_supports("avx512bw")) return Simd::Avx512;
    return Simd::Avx512Bw;
#else
    return Simd::Plain;
#endif
  }();
  switch (requested) {
    case SelectionKernels::Plain:
      return Simd::Plain;
    case SelectionKernels::Avx512:
      return detected == Simd::Plain ? Simd::Plain : Simd::Avx512;
    case SelectionKernels::Best:
      break;
  }
  return detected;
}

TargetCostKernel targetCostKernel(Simd simd) {
#ifdef THEAD_HAVE_X86_KERNELS
  if (simd != Simd::Plain) return &targetCostsAvx512;
#else
  (void)simd;
#endif
  return &targetCostsPlain;
}

size_t atMost(Simd simd, const float* v, size_t count, float threshold, uint32_t* out) {
#ifdef THEAD_HAVE_X86_KERNELS
  return simd != Simd::Plain ? atMostAvx512(v, count, threshold, out) : atMostPlain(v, count, threshold, out);
#else
  (void)simd;
  return atMostPlain(v, count, threshold, out);
#endif
}

// The clones stay in this translation unit (GCC resolves target_clones per unit); the
// functions of the header call them.
namespace {

/// The concatenation cost of Eq. 3-4/3-5 to another sequence from x to `count` feature vectors
/// stored feature-major (cols[c * stride + i]), over k features: wv * f + jump. The Euclidean
/// distance as |x|^2 + |y|^2 - 2 x.y (one multiply-add a feature; yy holds the |y|^2).
THEAD_SIMD_CLONES
void joinCostsClones(const float* __restrict x, const float* __restrict cols, const float* __restrict yy, size_t count,
                     size_t stride, int k, bool block, float norm, float wv, float jump, float* __restrict out) {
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
      for (int i = 0; i < 16; ++i)
        out[i0 + i] = wv * std::sqrt(std::max(0.f, (acc[i] + xx + yy[i0 + i]) * norm)) + jump;
    }
  }
}

/// The first i minimizing acc[i] + w * cc[i] (count if none is finite); its value in best.
THEAD_SIMD_CLONES
size_t argminPlusClones(const float* __restrict acc, const float* __restrict cc, float w, size_t count,
                        float* __restrict scratch, float& best) {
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

}  // namespace

void joinCosts(const float* __restrict x, const float* __restrict cols, const float* __restrict yy, size_t count,
               size_t stride, int k, bool block, float norm, float wv, float jump, float* __restrict out) {
  joinCostsClones(x, cols, yy, count, stride, k, block, norm, wv, jump, out);
}

size_t argminPlus(const float* __restrict acc, const float* __restrict cc, float w, size_t count,
                  float* __restrict scratch, float& best) {
  return argminPlusClones(acc, cc, w, count, scratch, best);
}

}  // namespace thead::core::detail

namespace thead::core {

const char* unitSelectionKernel(SelectionKernels requested) {
  switch (detail::simdFor(requested)) {
    case detail::Simd::Avx512Bw:
      return "avx512bw (16-bit screen, exact re-rank)";
    case detail::Simd::Avx512:
      return "avx512";
    case detail::Simd::Plain:
      break;
  }
  return "plain";
}

std::optional<SelectionKernels> selectionKernelsFromName(std::string_view name) {
  if (name == "best") return SelectionKernels::Best;
  if (name == "avx512") return SelectionKernels::Avx512;
  if (name == "plain") return SelectionKernels::Plain;
  return std::nullopt;
}

}  // namespace thead::core
