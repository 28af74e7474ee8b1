// One simulation on several threads gives the trajectory of one thread, to the bit: positions,
// velocities, orientations, angular velocities, forces and torques of every body, every contact
// with its force (the tangential part is the contact history), and the energy report, after
// thousands of steps with contacts forming and breaking, walls, and Eq. 9 on.
#include <grains/boundary/box_walls.hpp>
#include <grains/boundary/gravity.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/core/parallel.hpp>
#include <grains/longrange/coarse_lennard_jones.hpp>
#include <grains/neighbor/linked_cells.hpp>
#include <grains/rotation/no_squish.hpp>
#include <grains/simulation.hpp>
#include <memory>
#include <set>
#include <utility>
#include <vector>

#include "grains_test.hpp"
#include "step/fingerprint.hpp"
#include "step/pile.hpp"

namespace file_test_threads {

using namespace grains;
using test::fingerprint;
using test::PaperTriplet;
using test::touching;

namespace {
const HertzMindlin law = test::pile_law();

/// Runs `make()` on 1, 2 and 3 threads for `chunks` x `steps` steps; the fingerprints must be
/// equal at the start and after every chunk, and on the way at least `min_changes` contacts must
/// have formed and as many ended.
template <class Make>
void require_same_on_any_thread_count(Make make, int chunks, std::size_t steps,
                                      std::size_t min_changes) {
  auto one = make(1), two = make(2), three = make(3);
  REQUIRE(one->threads() == 1);
  REQUIRE(two->threads() == 2);
  REQUIRE(three->threads() == 3);
  for (auto* s : {one.get(), two.get(), three.get()}) s->initialize();
  std::size_t formed = 0, ended = 0;
  auto before = touching(*one);
  const std::size_t at_start = before.size();
  for (int k = 0; k <= chunks; ++k) {
    if (k > 0) {
      for (auto* s : {one.get(), two.get(), three.get()}) s->run(steps);
      const auto now = touching(*one);
      for (const auto& c : now) formed += before.count(c) == 0;
      for (const auto& c : before) ended += now.count(c) == 0;
      before = now;
    }
    const auto f1 = fingerprint(*one);
    REQUIRE(f1 == fingerprint(*two));
    REQUIRE(f1 == fingerprint(*three));
  }
  INFO("contacts at the start " << at_start << ", formed " << formed << ", ended " << ended);
  REQUIRE(formed >= min_changes);
  REQUIRE(ended >= min_changes);
  REQUIRE(one->wall_contact_count() + at_start > 0);
}
}  // namespace

TEST_CASE("a pile gives the same bits on 1, 2 and 3 threads", "[threads][step]") {
  if (!parallel::available) {
    WARN("compiled without OpenMP: one thread only");
    return;
  }
  // 600 triplets: two rotation slices, several pieces of the touch test, many contact blocks.
  using Pile = Simulation<PaperTriplet, HertzMindlin, LinkedCells, BoxWalls, Gravity>;
  const int n = 600;
  auto make = [&](int threads) {
    auto s = std::make_unique<Pile>(law, LinkedCells{},
                                    BoxWalls{.lower = {0, 0, 0}, .upper = test::pile_box(n)},
                                    Gravity{{0, 0, -2e5}});
    s->set_threads(threads);
    s->set_min_bodies_per_thread(8);  // every pass on every thread
    test::place_jammed(*s, n, test::shuffled_cells(n));
    return s;
  };
  require_same_on_any_thread_count(make, 4, 1500, 100);
}

TEST_CASE("a cohesive pile (Eq. 9) gives the same bits on 1, 2 and 3 threads",
          "[threads][step][longrange]") {
  if (!parallel::available) {
    WARN("compiled without OpenMP: one thread only");
    return;
  }
  using Cohesive =
      Simulation<PaperTriplet, HertzMindlin, CoarseLennardJones, LinkedCells, BoxWalls, Gravity>;
  const int n = 90;
  auto make = [&](int threads) {
    auto s = std::make_unique<Cohesive>(
        law, CoarseLennardJones{.epsilon = 2e-20, .effective_radius = 3.15e-7}, LinkedCells{},
        BoxWalls{.lower = {0, 0, 0}, .upper = test::pile_box(n)}, Gravity{{0, 0, -2e5}});
    s->set_threads(threads);
    s->set_min_bodies_per_thread(8);  // every pass on every thread
    test::place_jammed(*s, n, test::shuffled_cells(n));
    return s;
  };
  require_same_on_any_thread_count(make, 4, 2500, 20);
}

TEST_CASE(
    "a pile with the paper's stiff damping gives the same bits on 1, 2 and 3 threads, in both "
    "readings",
    "[threads][step][stiff][slow]") {
  if (!parallel::available) {
    WARN("compiled without OpenMP: one thread only");
    return;
  }
  // The literal gamma_n solved implicitly (the serial solve reads what the parallel passes
  // wrote); clamped with over-relaxed Gauss-Seidel, as printed with conjugate gradients (on the
  // team) and with the default solver.
  using Pile =
      Simulation<PaperTriplet, HertzMindlin, ImplicitDamping, LinkedCells, BoxWalls, Gravity>;
  const int n = 90;
  // Clamped (Gauss-Seidel), as printed with conjugate gradients on the team, and as printed with
  // the default solver (Gauss-Seidel-preconditioned conjugate gradients, one thread).
  for (const auto& [clamp, jacobi] : {std::pair{true, false}, {false, true}, {false, false}}) {
    INFO((clamp ? "clamped" : jacobi ? "as printed, conjugate gradients" : "as printed, default"));
    HertzMindlin stiff = law;
    stiff.restitution.reset();
    stiff.gamma_n = 5e-4;
    stiff.stiff_damping = true;
    stiff.clamp_normal_force = clamp;
    auto make = [&](int threads) {
      auto s = std::make_unique<Pile>(stiff, LinkedCells{},
                                      BoxWalls{.lower = {0, 0, 0}, .upper = test::pile_box(n)},
                                      Gravity{{0, 0, -2e5}});
      s->set_threads(threads);
      s->set_min_bodies_per_thread(8);  // every pass on every thread
      if (jacobi)
        s->set_stiff_damping_solver({.method = StiffDampingSolver::Method::conjugate_gradient});
      test::place_jammed(*s, n, test::shuffled_cells(n));
      return s;
    };
    auto probe = make(1);  // the implicit solve is on, and solves a network
    probe->initialize();
    probe->run(100);
    REQUIRE(probe->stiff_damping_report().solves == 101);
    REQUIRE(probe->stiff_damping_report().max_iterations > 1);
    require_same_on_any_thread_count(make, 4, 1000, 10);
  }
}

TEST_CASE("thread counts are checked", "[threads]") {
  using Pile = Simulation<PaperTriplet, HertzMindlin, LinkedCells, BoxWalls, Gravity>;
  Pile s{law, LinkedCells{}, BoxWalls{.lower = {0, 0, 0}, .upper = test::pile_box(9)},
         Gravity{{0, 0, -9.81}}};
  REQUIRE_THROWS_WITH(s.set_threads(-1), grains_test::contains(">= 0"));
  s.set_threads(0);
  REQUIRE(s.threads() == parallel::default_threads());
  if (!parallel::available)
    REQUIRE_THROWS_WITH(s.set_threads(2), grains_test::contains("without OpenMP"));
}

namespace {
/// NoSquish seen through a scheme that records the batches it is given; Slices says whether it
/// declares accepts_slices.
template <bool Slices>
struct RecordingScheme {
  static constexpr std::string_view name = "recording";
  NoSquish inner;
  std::size_t largest = 0, smallest = ~std::size_t{0}, last_first = 0;
  void record(const RotationBatch& b) {
    largest = std::max(largest, b.size);
    smallest = std::min(smallest, b.size);
    last_first = std::max(last_first, b.first);
  }
  void initialize(const RotationBatch& b, double dt) { inner.initialize(b, dt); }
  void pre_force(const RotationBatch& b, double dt) {
    record(b);
    inner.pre_force(b, dt);
  }
  RotationReport post_force(const RotationBatch& b, double dt) {
    record(b);
    return inner.post_force(b, dt);
  }
  TimeStepLimit time_step_limit(const RotationBatch& b) const { return inner.time_step_limit(b); }
};
struct Sliced : RecordingScheme<true> {
  static constexpr bool accepts_slices = true;
};
struct Whole : RecordingScheme<false> {};
}  // namespace

TEST_CASE("a rotation scheme gets slices only when it says it accepts them",
          "[threads][rotation]") {
  // A scheme with per-body state of its own that ignores RotationBatch::first must get the
  // whole scene in one call (on one thread), as before threads.
  auto run = [](auto scheme) {
    using S = decltype(scheme);
    Simulation<PaperTriplet, HertzMindlin, S, LinkedCells, BoxWalls, Gravity> s{
        law, scheme, LinkedCells{}, BoxWalls{.lower = {0, 0, 0}, .upper = test::pile_box(600)},
        Gravity{{0, 0, -9.81}}};
    if (parallel::available) s.set_threads(2);
    test::place_pile(s, 600);
    s.run(3);
    return s.template policy<S>();
  };
  const Whole w = run(Whole{});
  REQUIRE(w.largest == 600);
  REQUIRE(w.smallest == 600);
  REQUIRE(w.last_first == 0);
  const Sliced sl = run(Sliced{});
  REQUIRE(sl.largest == rotation_slice);
  REQUIRE(sl.smallest == 600 % rotation_slice);
  REQUIRE(sl.last_first == 600 / rotation_slice * rotation_slice);
}

}  // namespace file_test_threads
