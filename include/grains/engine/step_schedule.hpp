#pragma once
// grains::detail::StepSchedule: how a step runs on its team of threads (docs/design.md,
// "Threads"). Owner computes: each thread has its own share of the bodies (parallel::SharePlan)
// in every pass, and the pieces of work that belong to bodies (contact blocks, chunks of the pair
// lists, rotation slices) run on the thread that owns their first body, so that a thread mostly
// reads what it wrote itself. A team starts only with at least min_bodies_per_thread() bodies
// per thread. The schedule keeps the team, the share plans with their cost weights, the flags a
// pass raises on its thread (a non-finite or too fast body, a stale neighbour list) and the stop
// they cause at the next wait. Which thread runs what never changes a result.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <grains/core/parallel.hpp>
#include <grains/core/share_plan.hpp>
#include <span>
#include <utility>
#include <vector>

namespace grains::detail {

// The weights of a body's work for the share plans, in units of the cheapest piece (one listed
// pair's touch test); their measurement is in docs/performance.md ("Thread shares"). The threads'
// measured times correct them every StepSchedule::balance_interval steps.
inline constexpr std::uint64_t body_pass_weight = 46;  ///< per body: kicks, turns, drift, placement
inline constexpr std::uint64_t gather_weight = 5;      ///< per touching contact in its gather
inline constexpr std::uint64_t listed_pair_weight = 1;  ///< per listed pair it owns (touch test)
inline constexpr std::uint64_t contact_weight = 28;     ///< per touching contact it owns (the law)
inline constexpr std::uint64_t long_range_weight = 7;   ///< per listed long-range pair it owns
inline constexpr std::uint64_t piece_floor_weight = 1;  ///< every body, so that none weighs 0

template <std::size_t Align>
class StepSchedule {
 public:
  /// The two kinds of work a step splits among its threads, each with its own shares: the
  /// per-body passes (kicks, turns, drift, sphere placement, the bodies' gathers) and the pieces
  /// that belong to bodies (touch-test chunks, contact blocks, long-range blocks). They are split
  /// apart because the same bodies cost differently in each.
  enum Work : std::size_t { body_work = 0, contact_work = 1 };
  /// What the passes of a step flag, per thread: a kick's non-finite body; a drift's non-finite
  /// (1) or too fast (2) body; a share's spheres past half the Verlet skin.
  enum Flag : std::size_t { kicked_flag = 0, moved_flag = 1, stale_flag = 2, flag_kinds = 3 };
  /// Steps between corrections of the shares by the threads' measured times.
  static constexpr std::size_t balance_interval = 16;

  void set_threads(int threads, const char* who) {
    threads_ = parallel::resolve_threads(threads, who);
  }
  int threads() const noexcept { return threads_; }
  void set_min_bodies_per_thread(std::size_t bodies) { share_bodies_ = bodies; }
  std::size_t min_bodies_per_thread() const noexcept { return share_bodies_; }
  /// A list changed: the shares are weighed again at the next step.
  void lists_changed() noexcept { shares_stale_ = true; }

  /// The team of a step over `bodies` bodies (at least min_bodies_per_thread() each), its shares
  /// planned and its flags cleared. load(per_body) fills the counts of each body, in
  /// parallel::BodyLoad, when the lists changed. Without OpenMP every team has one thread, and the
  /// plans are not compiled.
  template <class Load>
  int start_step(std::size_t bodies, Load&& load) {
    const int team = parallel::team_for(threads_, bodies, std::max(Align, share_bodies_));
    if constexpr (parallel::available) {
      if (team > 1) plan(team, bodies, load);
    }
    bad_.assign(flag_kinds * static_cast<std::size_t>(team), 0);
    return team;
  }

  /// A step on `team` threads: moves() on every thread (false: the step stopped); when a share
  /// found the neighbour list stale, the team ends, rebuild() runs between two teams (so that it
  /// can start threads of its own) and rest() on a new team; else rest() on the same team.
  template <class Moves, class Rebuild, class Rest>
  void run_step(int team, Moves&& moves, Rebuild&& rebuild, Rest&& rest) {
    bool rebuild_pending = false;
    team_.run(team, [&] {
      if (!moves()) return;
      if (any_flag(stale_flag)) {
        if (parallel::seat.thread == 0) rebuild_pending = true;
        return;  // every thread alike
      }
      rest();
    });
    if (rebuild_pending) {
      rebuild();
      team_.run(team, rest);
    }
  }

  /// body() on `team` threads (start_step's), with no stop of its own between passes: a caller
  /// whose step has a serial part between its teams (grains::mpi::DistributedSimulation's
  /// messages, on the thread that called it) runs each team so. An error of a serial part
  /// (once) is rethrown after the team.
  template <class Body>
  void run_team(int team, Body&& body) {
    team_.run(team, std::forward<Body>(body));
  }

  /// f(first, last, thread) for this thread's share of [0, bodies) for work of `kind` inside a
  /// step's team (timed); outside one, for every share on a team of its own.
  template <class F>
  void for_shares(std::size_t bodies, F&& f, Work kind = body_work) {
    if (team_.active()) {
      const auto t = static_cast<std::size_t>(parallel::seat.thread);
      const auto& bounds = plans_[kind].bounds();
      const std::size_t first = bounds[t], last = bounds[t + 1];
      if (first < last) team_.timed(kind, [&] { f(first, last, parallel::seat.thread); });
      return;
    }
    parallel::for_ranges(threads_, bodies, Align, share_bodies_, std::forward<F>(f));
  }
  /// Owner computes: f(first, last, thread) for the pieces of work that belong to this thread's
  /// bodies. `first_piece(b)` is the first piece that belongs to a body >= b: monotone, 0 at
  /// b = 0, the number of pieces at the body count. The pieces never depend on the thread count.
  template <class FirstPiece, class F>
  void for_owned(std::size_t bodies, FirstPiece&& first_piece, F&& f) {
    for_shares(
        bodies,
        [&](std::size_t b, std::size_t e, int thread) {
          const std::size_t p0 = first_piece(b), p1 = first_piece(e);
          if (p0 < p1) f(p0, p1, thread);
        },
        contact_work);
  }
  /// f(k) for k in this thread's even share of [0, pieces) (all of them alone): work too small
  /// to plan (the walls).
  template <class F>
  static void for_even_pieces(std::size_t pieces, F&& f) {
    const auto s = parallel::share(pieces, 1, static_cast<std::size_t>(parallel::seat.thread),
                                   static_cast<std::size_t>(parallel::seat.team));
    for (std::size_t k = s.first; k < s.last; ++k) f(k);
  }

  /// Waits for the team.
  void sync() const noexcept { team_.sync(); }
  /// f() on one thread, the others waiting (an exception kept for after the team).
  template <class F>
  void once(F&& f) {
    team_.once(std::forward<F>(f));
  }
  /// True on every thread once a serial part failed (after a wait).
  bool failed() const noexcept { return team_.failed(); }

  /// This thread's flag of kind f.
  unsigned char& flag(Flag f, int thread) {
    return bad_[f * (bad_.size() / flag_kinds) + static_cast<std::size_t>(thread)];
  }
  /// The flags of one kind OR-ed over the threads (read after a wait).
  unsigned any_flag(Flag f) const {
    const std::size_t T = bad_.size() / flag_kinds;
    unsigned any = 0;
    for (std::size_t t = 0; t < T; ++t) any |= bad_[f * T + t];
    return any;
  }
  /// After a wait, on every thread alike: whether a kick or drift flagged a body; if so the step
  /// stops: stop(non_finite) raises the error on one thread (rethrown after the team).
  template <class Stop>
  bool stopped(Stop&& stop) {
    team_.sync();
    const unsigned kicked = any_flag(kicked_flag), moved = any_flag(moved_flag);
    if (!kicked && !moved) return false;
    team_.once([&] { stop(kicked || (moved & 1)); });
    return true;
  }

 private:
  /// The shares of a team of `team` threads: equal work, not equal bodies. Each body weighs what
  /// its passes cost on one thread (the weights above), weighed again when a list changes (with
  /// the contacts touching then), and every balance_interval steps the threads' measured times
  /// correct the weights.
  template <class Load>
  void plan(int team, std::size_t nb, Load&& load) {
    bool replan = plans_[0].bounds().size() != static_cast<std::size_t>(team) + 1;
    if (shares_stale_ || plans_[0].bodies() != nb) {
      load_.assign(nb, parallel::BodyLoad{});
      load(std::span<parallel::BodyLoad>(load_));
      plans_[body_work].weigh(nb, [&](std::size_t b) {
        return body_pass_weight + gather_weight * std::uint64_t{load_[b].touching};
      });
      plans_[contact_work].weigh(nb, [&](std::size_t b) {
        const parallel::BodyLoad& l = load_[b];
        return contact_weight * std::uint64_t{l.touching} + listed_pair_weight * l.listed +
               long_range_weight * l.long_range + piece_floor_weight;
      });
      shares_stale_ = false;
      replan = true;
    } else if (!replan && ++steps_since_balance_ >= balance_interval) {
      for (std::size_t k : {body_work, contact_work}) plans_[k].measured(team_.take_busy(k));
      replan = true;
    }
    if (replan) {
      for (std::size_t k : {body_work, contact_work}) {
        plans_[k].plan(team, Align);
        team_.take_busy(k);  // measured from here on under the new shares
      }
      steps_since_balance_ = 0;
    }
  }

  int threads_ = parallel::default_threads();
  std::size_t share_bodies_ = 512;            ///< set_min_bodies_per_thread
  parallel::Team team_;                       ///< the team of the step running now
  std::array<parallel::SharePlan, 2> plans_;  ///< [Work] the shares of the bodies
  bool shares_stale_ = true;                  ///< a list changed since the shares were weighed
  std::vector<parallel::BodyLoad> load_;      ///< [body] scratch of plan()
  std::size_t steps_since_balance_ = 0;
  std::vector<unsigned char> bad_;  ///< [kind * team + thread] the flags of the step running now
};

}  // namespace grains::detail
