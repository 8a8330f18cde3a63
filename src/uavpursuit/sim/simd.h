// The simulator's SIMD vocabulary (internal to sim/): GCC vector types of 4 (AVX) and 8 (AVX-512) doubles
// and the few operations the vector kernels need beyond the operators. A kernel is one template over the
// vector type, instantiated into a `target("avx")` and a `target("avx512f")` function marked `flatten`, so
// every helper inlines with that function's instruction set (the helpers below carry their own target only
// where they use an instruction-set builtin). Only IEEE add/sub/mul/div/sqrt, exact rounding to integers and
// compare-and-select are used, and nothing is contracted to FMA (-ffp-contract=off), so a lane computes
// exactly what the scalar code computes: the kernels are bitwise equal to the scalar functions.
#pragma once

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define UAVP_HAVE_SIMD_KERNELS 1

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

__attribute__((target("avx"))) inline VD4 SqrtV(VD4 x) { return __builtin_ia32_sqrtpd256(x); }
__attribute__((target("avx512f"))) inline VD8 SqrtV(VD8 x) { return __builtin_ia32_sqrtpd512_mask(x, x, -1, 4); }

/// Round to an integer: toward -inf (Floor) or toward zero (Trunc), exactly.
__attribute__((target("avx"))) inline VD4 FloorV(VD4 x) { return __builtin_ia32_roundpd256(x, 1); }
__attribute__((target("avx512f"))) inline VD8 FloorV(VD8 x) { return __builtin_ia32_rndscalepd_mask(x, 1, x, -1, 4); }
__attribute__((target("avx"))) inline VD4 TruncV(VD4 x) { return __builtin_ia32_roundpd256(x, 3); }
__attribute__((target("avx512f"))) inline VD8 TruncV(VD8 x) { return __builtin_ia32_rndscalepd_mask(x, 3, x, -1, 4); }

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
