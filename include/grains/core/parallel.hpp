#pragma once
// Threads inside one Simulation (OpenMP), with results that do not depend on the thread count.
//
// The rule every pass follows: work is cut into pieces whose boundaries do not depend on the
// thread count (elements, or fixed-size chunks), each piece writes only its own outputs, and
// whatever is summed across pieces is summed afterwards in piece order by one thread. So a
// trajectory is the same to the bit on 1, 2 or 64 threads; no atomics, no reductions whose order
// depends on scheduling. Without OpenMP (a compiler or build without -fopenmp) every pass runs
// serially through the same code, with the same results. A Simulation step runs all its passes
// in one Team (one parallel region, barriers between passes, serial parts on one thread); the
// loops below serve passes outside a step (set-up, rebuilds).
#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#if defined(_OPENMP)
#include <omp.h>

#include <chrono>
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
    throw std::invalid_argument(std::string(who) +
                                ": the thread count must be >= 0 (0: OpenMP's "
                                "default, OMP_NUM_THREADS), got " +
                                std::to_string(requested));
  if (requested == 0) return default_threads();
  if (requested > 1 && !available)
    throw std::invalid_argument(
        std::string(who) + ": " + std::to_string(requested) +
        " threads asked for, but this program was compiled without OpenMP; "
        "build with OpenMP (-fopenmp, or CMake's OpenMP::OpenMP_CXX) or ask "
        "for 1 thread");
  return requested;
}

/// The threads worth starting for `items` pieces of work when each thread should get at least
/// `min_per_thread` of them (starting a team costs a few microseconds): at most `threads`.
inline int team_for(int threads, std::size_t items, std::size_t min_per_thread) {
  const std::size_t useful = min_per_thread ? items / min_per_thread : items;
  return static_cast<int>(
      std::max<std::size_t>(1, std::min<std::size_t>(static_cast<std::size_t>(threads), useful)));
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

/// This thread's seat in the team of the step it is running: Simulation::step opens one team per
/// step (a fork costs about two barriers) and runs every pass of the step inside it, each thread
/// on its own share of the bodies, with barriers where a pass reads what another thread wrote.
/// {0, 1} outside a step team, and inside Team::once (the one thread running a serial part).
struct Seat {
  int thread = 0, team = 1;
};
inline thread_local Seat seat;

#if defined(_OPENMP)
namespace detail {
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace detail
#endif

/// What a step team needs besides its seats: the error a serial part raised (an exception may not
/// leave a parallel region; it is kept and rethrown after the region).
class Team {
 public:
  bool active() const noexcept { return available && seat.team > 1; }
  /// Waits for the whole team (nothing outside a team).
  void sync() const noexcept {
#if defined(_OPENMP)
    if (seat.team > 1) {
#pragma omp barrier
    }
#endif
  }
  /// f() on one thread of the team, the others waiting at its end; outside a team, f() here. An
  /// exception from f is kept (failed() turns true for every thread after the wait).
  template <class F>
  void once(F&& f) {
#if defined(_OPENMP)
    if (seat.team > 1) {
#pragma omp single
      {
        const Seat mine = seat;
        seat = Seat{};
        try {
          if (!error_) f();
        } catch (...) {
          error_ = std::current_exception();
        }
        seat = mine;
      }
      return;
    }
#endif
    f();
  }
  /// True on every thread after a wait once a serial part failed: the rest of the step is skipped.
  bool failed() const noexcept { return error_ != nullptr; }
  /// Kinds of work timed apart (Simulation: per-body passes, contact pieces).
  static constexpr std::size_t kinds = 2;
  /// f() on this thread's share, timed as work of `kind` when inside a team (only with OpenMP).
  template <class F>
  void timed(std::size_t kind, F&& f) {
#if defined(_OPENMP)
    if (seat.team > 1 && busy_.size() == kinds * static_cast<std::size_t>(seat.team)) {
      const auto t0 = std::chrono::steady_clock::now();
      f();
      busy_[kind * static_cast<std::size_t>(seat.team) + static_cast<std::size_t>(seat.thread)]
          .seconds += detail::seconds_since(t0);
      return;
    }
#endif
    (void)kind;
    f();
  }
  /// The seconds each thread spent on its shares of `kind` since the last call, and the count
  /// restarted (parallel::SharePlan::measured).
  std::vector<double> take_busy(std::size_t kind) {
    std::vector<double> s;
    const std::size_t T = busy_.size() / kinds;
    for (std::size_t t = 0; t < T; ++t)
      s.push_back(std::exchange(busy_[kind * T + t].seconds, 0.0));
    return s;
  }
  /// Runs body() on `team` threads (body() alone for one) and rethrows a kept error afterwards.
  template <class Body>
  void run(int team, Body&& body) {
#if defined(_OPENMP)
    if (team > 1) {
      error_ = nullptr;
      if (busy_.size() != kinds * static_cast<std::size_t>(team))
        busy_.assign(kinds * static_cast<std::size_t>(team), Busy{});
#pragma omp parallel num_threads(team)
      {
        seat = Seat{omp_get_thread_num(), omp_get_num_threads()};
        body();
        seat = Seat{};
      }
      if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
      return;
    }
#endif
    (void)team;
    body();
  }

 private:
  std::exception_ptr error_;
  struct alignas(64) Busy {  // one cache line per thread
    double seconds = 0.0;
  };
  std::vector<Busy> busy_;
};

/// Thread t's share of [0, n) among T threads: one contiguous range, boundaries at multiples of
/// `align`. Every pass that splits by shares gives thread t the same elements.
struct Share {
  std::size_t first, last;
};
inline Share share(std::size_t n, std::size_t align, std::size_t t, std::size_t T) {
  const std::size_t units = (n + align - 1) / align;
  return {std::min(n, units * t / T * align), std::min(n, units * (t + 1) / T * align)};
}

/// Calls f(begin, end, thread) on up to `threads` threads (each with at least `min_per_thread`
/// elements) for one contiguous range of [0, n) each (its share(), boundaries at multiples of
/// `align`), for loops over elements independent of each other (no result may depend on where
/// ranges split).
template <class F>
void for_ranges(int threads, std::size_t n, std::size_t align, std::size_t min_per_thread, F&& f) {
#if defined(_OPENMP)
  const int team = team_for(threads, n, std::max(align, min_per_thread));
  if (team > 1) {
#pragma omp parallel num_threads(team)
    {
      const auto t = static_cast<std::size_t>(omp_get_thread_num());
      const Share s = share(n, align, t, static_cast<std::size_t>(omp_get_num_threads()));
      if (s.first < s.last) f(s.first, s.last, static_cast<int>(t));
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
