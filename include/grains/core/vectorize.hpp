#pragma once
// Loop and inlining hints for the structure-of-arrays batch loops (rotation, contacts).

// Loops over the structure-of-arrays storage write several arrays that the compiler cannot prove
// distinct, and the alias checks it would need exceed its budget, so it would not vectorise them.
// Every batch array of grains is its own allocation: tell the compiler so on those loops.
#if defined(__clang__)
#define GRAINS_VECTORIZE_LOOP _Pragma("clang loop vectorize(assume_safety)")
#elif defined(__GNUC__)
#define GRAINS_VECTORIZE_LOOP _Pragma("GCC ivdep")
#else
#define GRAINS_VECTORIZE_LOOP
#endif

// The batch loops vectorise only if every helper they call is inlined; the sincos and rotor
// bodies are large enough that GCC's inliner would otherwise keep them as scalar calls.
// A loop whose flags are OR-ed across iterations, vectorised through OpenMP's simd construct
// (GCC 12 leaves such a loop scalar otherwise); nothing without OpenMP.
#define GRAINS_PRAGMA(x) _Pragma(#x)
#if defined(_OPENMP)
#define GRAINS_SIMD_OR(...) GRAINS_PRAGMA(omp simd reduction(| : __VA_ARGS__))
#else
#define GRAINS_SIMD_OR(...)
#endif

#if defined(__GNUC__)
#define GRAINS_INLINE [[gnu::always_inline]] inline
#else
#define GRAINS_INLINE inline
#endif

// A lane kernel kept out of line: inlined into the contact pass, it made that function large
// enough that GCC spilled its gather and scatter loops (measured: the packed step 1.5-1.8 times
// slower, depending on which other code GCC chose to inline).
#if defined(__GNUC__)
#define GRAINS_NOINLINE [[gnu::noinline]]
#else
#define GRAINS_NOINLINE
#endif

namespace grains {
/// Asks for the cache line holding p ahead of its use (no effect where the compiler offers no
/// prefetch builtin).
inline void prefetch(const void* p) {
#if defined(__GNUC__)
  __builtin_prefetch(p);
#else
  (void)p;
#endif
}
}  // namespace grains
