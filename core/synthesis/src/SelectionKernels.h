#pragma once
// The unit selection's inner loops (internal to core/synthesis): the target costs of Eq. 3-2
// over a candidate list, the concatenation costs of Eq. 3-4/3-5 against a state, and the
// beam's threshold scans, each in a plain version and, on x86-64, AVX-512 versions chosen at
// run time (SelectionOptions::kernels). Every version gives the same floats.

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "thead/phonetics/Phoneme.h"
#include "thead/synthesis/UnitSelection.h"

#if defined(__GNUC__) && defined(__x86_64__)
#define THEAD_HAVE_X86_KERNELS 1
#endif

// The two hot loops are compiled for AVX-512 and AVX2 besides the baseline, the best one chosen
// at run time (GCC function multiversioning); the code is plain loops the compiler vectorizes.
// Not under ThreadSanitizer: GCC instruments the clones' ifunc resolver, which the dynamic
// loader runs before TSan's runtime is up (the program crashes as it loads).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__SANITIZE_THREAD__)
#define THEAD_SIMD_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define THEAD_SIMD_CLONES
#endif

namespace thead::core::detail {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kRow = 64;  // padded row of the weighted distance table (kPhonemeCount <= 64)
static_assert(kPhonemeCount <= kRow);

/// What the search runs: the processor's widest kernels, capped by SelectionOptions::kernels.
enum class Simd { Plain, Avx512, Avx512Bw };
Simd simdFor(SelectionKernels requested);

/// Target costs of Eq. 3-2 with the weights folded into the rows: out[k] = sum_i rows[i][ctx[i][k]]
/// over `count` candidates whose contexts are stored position-major (ctx[i * count + k]).
using TargetCostKernel = void (*)(const uint8_t*, size_t, int, const float*, float*);
TargetCostKernel targetCostKernel(Simd simd);

/// Eq. 3-2 for one candidate from its context (entry-major), summed in position order as the
/// kernels do.
inline float exactCost(const uint8_t* context, int span, const float* rows) {
  float sum = 0.f;
  for (int i = 0; i < span; ++i) sum += rows[static_cast<size_t>(i) * kRow + context[i]];
  return sum;
}

/// Positions k with v[k] <= threshold, written to out (room for count); returns how many.
size_t atMost(Simd simd, const float* v, size_t count, float threshold, uint32_t* out);

#ifdef THEAD_HAVE_X86_KERNELS
/// Target costs in 16-bit fixed point (qrows: the rows scaled and rounded), for the screen.
__attribute__((target("avx512f,avx512bw"))) void quantizedCostsAvx512(const uint8_t* __restrict ctx, size_t count,
                                                                      int span, const uint16_t* __restrict qrows,
                                                                      uint16_t* __restrict out);
/// Positions k with v[k] <= threshold, written to out; returns how many.
__attribute__((target("avx512f,avx512bw"))) size_t atMostU16Avx512(const uint16_t* __restrict v, size_t count,
                                                                   uint16_t threshold, uint32_t* __restrict out);
#endif

/// The concatenation cost of Eq. 3-4/3-5 to another sequence from x to `count` feature vectors
/// stored feature-major (cols[c * stride + i]), over k features: wv * f + jump (count a
/// multiple of 16). Runs the widest clone the processor has (THEAD_SIMD_CLONES).
void joinCosts(const float* __restrict x, const float* __restrict cols, const float* __restrict yy, size_t count,
               size_t stride, int k, bool block, float norm, float wv, float jump, float* __restrict out);

/// The first i minimizing acc[i] + w * cc[i] (count if none is finite); its value in best.
size_t argminPlus(const float* __restrict acc, const float* __restrict cc, float w, size_t count,
                  float* __restrict scratch, float& best);

/// The lists of the lookup table for a viseme level and context extents (SelectionDatabase::lists,
/// listOf and contexts for other extents than the database's own).
std::vector<SelectionDatabase::CandidateList> makeLists(const SelectionDatabase& db, int level, int nl, int nr,
                                                        std::array<int16_t, kPhonemeCount>& listOf,
                                                        std::vector<uint8_t>& byEntry);

}  // namespace thead::core::detail
