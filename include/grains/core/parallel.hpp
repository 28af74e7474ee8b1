#pragma once
// Threads inside one Simulation (OpenMP), with results that do not depend on the thread count.
//
// The rule every pass follows: work is cut into pieces whose boundaries do not depend on the
// thread count (elements, or fixed-size chunks), each piece writes only its own outputs, and
// whatever is summed across pieces is summed afterwards in piece order by one thread. So a
// trajectory is the same to the bit on 1, 2 or 64 threads; no atomics, no reductions whose order
// depends on scheduling. Without OpenMP (a compiler or build without -fopenmp) every pass runs
// serially through the same code, with the same results.
#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <stdexcept>
#include <string>

#if defined(_OPENMP)
#include <omp.h>
#endif

namespace grains::parallel {

/// True when this translation unit was compiled with OpenMP.
inline constexpr bool available =
#if defined(_OPENMP)
    true;
#else
    false;
#endif

/// The team size OpenMP would use by default (OMP_NUM_THREADS, else the cores); 1 without OpenMP.
inline int default_threads() {
#if defined(_OPENMP)
  return omp_get_max_threads();
#else
  return 1;
#endif
}

/// A thread count a caller asked for, checked: 0 means default_threads(); more than one thread
/// without OpenMP is refused (it would silently run on one).
inline int resolve_threads(int requested, const char* who) {
  if (requested < 0)
    throw std::invalid_argument(std::string(who) + ": the thread count must be >= 0 (0: OpenMP's "
                                "default, OMP_NUM_THREADS), got " + std::to_string(requested));
  if (requested == 0) return default_threads();
  if (requested > 1 && !available)
    throw std::invalid_argument(std::string(who) + ": " + std::to_string(requested) +
                                " threads asked for, but this program was compiled without OpenMP; "
                                "build with OpenMP (-fopenmp, or CMake's OpenMP::OpenMP_CXX) or ask "
                                "for 1 thread");
  return requested;
}

/// The threads worth starting for `items` pieces of work when each thread should get at least
/// `min_per_thread` of them (starting a team costs a few microseconds): at most `threads`.
inline int team_for(int threads, std::size_t items, std::size_t min_per_thread) {
  const std::size_t useful = min_per_thread ? items / min_per_thread : items;
  return static_cast<int>(std::max<std::size_t>(1, std::min<std::size_t>(static_cast<std::size_t>(threads), useful)));
}

/// Calls f(i, thread) for i in [0, n) on up to `threads` threads (each with at least
/// `min_per_thread` indices), each thread taking one contiguous share (static schedule). f must
/// write only what belongs to i. Which thread runs i never changes a result.
template <class F>
void for_each_index(int threads, std::size_t n, std::size_t min_per_thread, F&& f) {
#if defined(_OPENMP)
  const int team = team_for(threads, n, min_per_thread);
  if (team > 1) {
#pragma omp parallel for num_threads(team) schedule(static)
    for (std::ptrdiff_t i = 0; i < static_cast<std::ptrdiff_t>(n); ++i)
      f(static_cast<std::size_t>(i), omp_get_thread_num());
    return;
  }
#endif
  (void)threads;
  (void)min_per_thread;
  for (std::size_t i = 0; i < n; ++i) f(i, 0);
}

/// Calls f(begin, end, thread) on up to `threads` threads (each with at least `min_per_thread`
/// elements) for one contiguous range of [0, n) each (boundaries at multiples of `align`), for
/// loops over elements independent of each other (no result may depend on where ranges split).
template <class F>
void for_ranges(int threads, std::size_t n, std::size_t align, std::size_t min_per_thread, F&& f) {
#if defined(_OPENMP)
  const int team = team_for(threads, n, std::max(align, min_per_thread));
  if (team > 1) {
#pragma omp parallel num_threads(team)
    {
      const auto t = static_cast<std::size_t>(omp_get_thread_num());
      const auto T = static_cast<std::size_t>(omp_get_num_threads());
      const std::size_t units = (n + align - 1) / align;
      const std::size_t b = std::min(n, units * t / T * align), e = std::min(n, units * (t + 1) / T * align);
      if (b < e) f(b, e, static_cast<int>(t));
    }
    return;
  }
#endif
  (void)threads;
  (void)align;
  (void)min_per_thread;
  if (n > 0) f(std::size_t{0}, n, 0);
}

}  // namespace grains::parallel
