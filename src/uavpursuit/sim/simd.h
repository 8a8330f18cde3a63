// The simulator's SIMD vocabulary (internal to sim/): GCC vector types of 4 (AVX) and 8 (AVX-512) doubles
// and the few operations the vector kernels need beyond the operators. A kernel is one template over the
// vector type, instantiated into a `target("avx")` and a `target("avx512f")` function marked `flatten`, so
// every helper inlines with that function's instruction set (the helpers below carry their own target only
// where they use an instruction-set builtin). Only IEEE add/sub/mul/div/sqrt, exact rounding to integers and
// compare-and-select are used, and nothing is contracted to FMA (-ffp-contract=off), so a lane computes
// exactly what the scalar code computes: the kernels are bitwise equal to the scalar functions.
#pragma once

// GCC only: clang rejects these generic vectors passed between the untargeted kernel templates ("changes the
// ABI"), so a clang build (scripts/fuzz.sh) runs the scalar functions the kernels are bitwise equal to.
#if defined(__GNUC__) && !defined(__clang__) && (defined(__x86_64__) || defined(__i386__))
#define UAVP_HAVE_SIMD_KERNELS 1

#include <immintrin.h>

#include <cstddef>
#include <utility>

// The vector types only cross calls that are inlined (flatten), so their ABI never matters; GCC would warn at
// the end of every file that instantiates a kernel, hence no push/pop.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace uavpursuit::sim::simd {

typedef double VD4 __attribute__((vector_size(32)));
typedef double VD8 __attribute__((vector_size(64)));

template <class VD>
inline constexpr int kLanes = static_cast<int>(sizeof(VD) / sizeof(double));

__attribute__((target("avx"))) inline VD4 SqrtV(VD4 x) { return _mm256_sqrt_pd(x); }
__attribute__((target("avx512f"))) inline VD8 SqrtV(VD8 x) { return _mm512_sqrt_pd(x); }

/// Whether some lane of (y, x) takes FastAtan2's special cases (an infinite or NaN input, or both zero), and
/// whether some lane of a is outside FastSinCos's reduced range (-1e6, 1e6) (or NaN): one vector test each
/// instead of a loop over the lanes (intrinsics: GCC lowers some generic vector comparisons lane by lane).
__attribute__((target("avx"))) inline bool AnySpecialAtan2(VD4 y, VD4 x) {
  const __m256d zero = _mm256_setzero_pd();
  const __m256d ok = _mm256_and_pd(
      _mm256_and_pd(_mm256_cmp_pd(_mm256_sub_pd(x, x), zero, _CMP_EQ_OQ), _mm256_cmp_pd(_mm256_sub_pd(y, y), zero, _CMP_EQ_OQ)),
      _mm256_or_pd(_mm256_cmp_pd(x, zero, _CMP_NEQ_OQ), _mm256_cmp_pd(y, zero, _CMP_NEQ_OQ)));
  return _mm256_movemask_pd(ok) != 0xf;
}
__attribute__((target("avx512f"))) inline bool AnySpecialAtan2(VD8 y, VD8 x) {
  const __m512d zero = _mm512_setzero_pd();
  const __mmask8 ok = _mm512_cmp_pd_mask(_mm512_sub_pd(x, x), zero, _CMP_EQ_OQ) &
                      _mm512_cmp_pd_mask(_mm512_sub_pd(y, y), zero, _CMP_EQ_OQ) &
                      (_mm512_cmp_pd_mask(x, zero, _CMP_NEQ_OQ) | _mm512_cmp_pd_mask(y, zero, _CMP_NEQ_OQ));
  return ok != 0xff;
}
__attribute__((target("avx"))) inline bool AnyOutsideSinCosRange(VD4 a) {
  const __m256d ok = _mm256_and_pd(_mm256_cmp_pd(a, _mm256_set1_pd(-1e6), _CMP_GT_OQ),
                                   _mm256_cmp_pd(a, _mm256_set1_pd(1e6), _CMP_LT_OQ));
  return _mm256_movemask_pd(ok) != 0xf;
}
__attribute__((target("avx512f"))) inline bool AnyOutsideSinCosRange(VD8 a) {
  const __mmask8 ok = _mm512_cmp_pd_mask(a, _mm512_set1_pd(-1e6), _CMP_GT_OQ) &
                      _mm512_cmp_pd_mask(a, _mm512_set1_pd(1e6), _CMP_LT_OQ);
  return ok != 0xff;
}

/// Lane masks for the kernels' selects and tests, as intrinsics (GCC lowers a generic vector mask combined
/// with `|` and read lane by lane into scalar code): Less / Greater give a mask (an AVX vector of all-ones
/// lanes, an AVX-512 mask register), Or combines two, Any tests one, Select(m, a, b) is m ? a : b lane by lane.
__attribute__((target("avx"))) inline __m256d Less(VD4 a, VD4 b) { return _mm256_cmp_pd(a, b, _CMP_LT_OQ); }
__attribute__((target("avx512f"))) inline __mmask8 Less(VD8 a, VD8 b) { return _mm512_cmp_pd_mask(a, b, _CMP_LT_OQ); }
__attribute__((target("avx"))) inline __m256d Greater(VD4 a, VD4 b) { return _mm256_cmp_pd(a, b, _CMP_GT_OQ); }
__attribute__((target("avx512f"))) inline __mmask8 Greater(VD8 a, VD8 b) {
  return _mm512_cmp_pd_mask(a, b, _CMP_GT_OQ);
}
__attribute__((target("avx"))) inline __m256d Or(__m256d a, __m256d b) { return _mm256_or_pd(a, b); }
inline __mmask8 Or(__mmask8 a, __mmask8 b) { return static_cast<__mmask8>(a | b); }
__attribute__((target("avx"))) inline bool Any(__m256d m) { return _mm256_movemask_pd(m) != 0; }
inline bool Any(__mmask8 m) { return m != 0; }
__attribute__((target("avx"))) inline VD4 Select(__m256d m, VD4 a, VD4 b) { return _mm256_blendv_pd(b, a, m); }
__attribute__((target("avx512f"))) inline VD8 Select(__mmask8 m, VD8 a, VD8 b) { return _mm512_mask_blend_pd(m, b, a); }

/// Round to an integer: toward -inf (Floor) or toward zero (Trunc), exactly.
__attribute__((target("avx"))) inline VD4 FloorV(VD4 x) { return _mm256_round_pd(x, _MM_FROUND_FLOOR); }
__attribute__((target("avx512f"))) inline VD8 FloorV(VD8 x) { return _mm512_roundscale_pd(x, _MM_FROUND_FLOOR); }
__attribute__((target("avx"))) inline VD4 TruncV(VD4 x) { return _mm256_round_pd(x, _MM_FROUND_TRUNC); }
__attribute__((target("avx512f"))) inline VD8 TruncV(VD8 x) { return _mm512_roundscale_pd(x, _MM_FROUND_TRUNC); }

template <class VD>
inline VD Splat(double x) {
  VD v;
  for (int l = 0; l < kLanes<VD>; ++l) v[l] = x;
  return v;
}

template <class VD, class F, std::size_t... I>
inline VD MakeImpl(F&& f, std::index_sequence<I...>) {
  return VD{f(static_cast<int>(I))...};
}

/// The vector {f(0), f(1), ...}, built in registers (writing lanes one by one through memory and then
/// reading the whole vector would stall on store forwarding).
template <class VD, class F>
inline VD Make(F&& f) {
  return MakeImpl<VD>(f, std::make_index_sequence<kLanes<VD>>());
}

/// Loads n <= kLanes doubles from p, the other lanes `pad`.
template <class VD>
inline VD LoadPadded(const double* p, int n, double pad) {
  if (n == kLanes<VD>) {
    VD v;
    __builtin_memcpy(&v, p, sizeof v);
    return v;
  }
  return Make<VD>([&](int l) { return l < n ? p[l] : pad; });
}

/// Stores the first n <= kLanes lanes of v to p.
template <class VD>
inline void StorePartial(VD v, int n, double* p) {
  if (n == kLanes<VD>) {
    __builtin_memcpy(p, &v, sizeof v);
    return;
  }
  for (int l = 0; l < n; ++l) p[l] = v[l];
}

/// std::clamp(v, lo, hi) lane by lane: v < lo ? lo : (hi < v ? hi : v) (NaN stays NaN, as in std::clamp).
template <class VD>
inline VD ClampV(VD v, VD lo, VD hi) {
  return v < lo ? lo : (hi < v ? hi : v);
}

}  // namespace uavpursuit::sim::simd

#endif
