#pragma once
// SIMD lanes for grains' lane-wise kernels (contacts): one kernel is written once as a template on
// its value type V and instantiated for V = grains::simd::Double (a vector register of doubles)
// and V = double (one lane: a build without SIMD).
//
// Double is std::experimental::native_simd<double> (ISO/IEC TS 19570:2018, Parallelism TS v2;
// libstdc++ >= 11) where the standard library has it, else double (one lane). Chosen over plain
// loops for the compiler to vectorise because GCC and Clang vectorise no loop that calls sqrt
// unless the user's build has -fno-math-errno (a header-only library cannot count on the user's
// flags), and over intrinsics because one portable header serves SSE2, AVX2 and AVX-512 alike
// (docs/performance.md has the measurement).
#include <cmath>
#include <cstddef>
#include <type_traits>

#if defined(GRAINS_NO_SIMD)
#define GRAINS_SIMD_TS 0
#elif __has_include(<experimental/simd>)
#include <experimental/simd>
#if defined(__cpp_lib_experimental_parallel_simd)
#define GRAINS_SIMD_TS 1
#if defined(__GNUC__) && !defined(__clang__) && defined(__AVX512F__)
#include <immintrin.h>
#endif
#else
#define GRAINS_SIMD_TS 0
#endif
#else
#define GRAINS_SIMD_TS 0
#endif

namespace grains::simd {

#if GRAINS_SIMD_TS
using Double = std::experimental::native_simd<double>;
/// Lane-wise square root.
[[gnu::always_inline]] inline Double sqrt(const Double& x) {
#if defined(__GNUC__) && !defined(__clang__) && defined(__AVX512F__)
  // GCC 12's _mm512_sqrt_pd, which std::experimental::sqrt calls, raises a false
  // -Wmaybe-uninitialized (GCC bug 105593, fixed in 12.3): the same instruction without it.
  return Double(__builtin_ia32_sqrtpd512_mask(static_cast<__m512d>(x), static_cast<__m512d>(x),
                                              static_cast<__mmask8>(-1), _MM_FROUND_CUR_DIRECTION));
#else
  return std::experimental::sqrt(x);
#endif
}
#else
using Double = double;
#endif
using std::sqrt;

/// Lanes of V (1 for double).
template <class V>
inline constexpr std::size_t width = [] {
  if constexpr (std::is_same_v<V, double>)
    return std::size_t{1};
  else
    return V::size();
}();

/// V from width<V> consecutive doubles at p.
template <class V>
[[gnu::always_inline]] inline V load(const double* p) {
#if GRAINS_SIMD_TS
  if constexpr (!std::is_same_v<V, double>)
    return V(p, std::experimental::element_aligned);
  else
#endif
    return *p;
}
/// Writes the lanes of v to width<V> consecutive doubles at p.
template <class V>
[[gnu::always_inline]] inline void store(double* p, const V& v) {
#if GRAINS_SIMD_TS
  if constexpr (!std::is_same_v<V, double>)
    v.copy_to(p, std::experimental::element_aligned);
  else
#endif
    *p = v;
}
/// f.template operator()<Double>(k) for k = 0, w, 2w, ... < n (w = width<Double>): lanes 0 ...
/// n-1 in whole registers, the last one reaching past n where n is not a multiple of w. The
/// caller's arrays have room up to the next multiple of w and their lanes past n are scratch
/// (their results are not read). Every lane goes through the one vector path, so its result does
/// not depend on its place (a scalar remainder may round otherwise where the compiler fuses
/// multiplies and adds: contact/lane_registers.hpp).
template <class F>
[[gnu::always_inline]] inline void by_registers(std::size_t n, F&& f) {
  constexpr std::size_t w = width<Double>;
  for (std::size_t k = 0; k < n; k += w) f.template operator()<Double>(k);
}

/// Lane 0 of v (v itself for one lane).
[[gnu::always_inline]] inline double first(double v) { return v; }
#if GRAINS_SIMD_TS
[[gnu::always_inline]] inline double first(const Double& v) { return v[0]; }
#endif

/// Whether m holds in any lane / in every lane (for branches on rare events, taken per register).
[[gnu::always_inline]] inline bool any(bool m) { return m; }
[[gnu::always_inline]] inline bool all(bool m) { return m; }
#if GRAINS_SIMD_TS
[[gnu::always_inline]] inline bool any(const Double::mask_type& m) {
  return std::experimental::any_of(m);
}
[[gnu::always_inline]] inline bool all(const Double::mask_type& m) {
  return std::experimental::all_of(m);
}
#endif

/// a where m holds, else b (lane by lane).
[[gnu::always_inline]] inline double select(bool m, double a, double b) { return m ? a : b; }
#if GRAINS_SIMD_TS
[[gnu::always_inline]] inline Double select(const Double::mask_type& m, const Double& a, Double b) {
#if defined(__clang__) && defined(__AVX512F__)
  // Clang 14 with libstdc++ 12: where(m, b) = a leaves b as it was for the AVX-512 (bit mask)
  // ABI, while any_of and popcount read m right; lane by lane instead (docs/building.md).
  return Double([&](auto i) { return m[i] ? a[i] : b[i]; });
#else
  std::experimental::where(m, b) = a;
  return b;
#endif
}
#endif

}  // namespace grains::simd
