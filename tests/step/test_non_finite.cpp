// A non-finite force, torque, velocity or position stops the run in the step it appears, naming
// the body (as add_particle numbered it) and the quantity; the steps before ran normally.
#include <algorithm>
#include <cmath>
#include <grains/boundary/box_walls.hpp>
#include <grains/boundary/gravity.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/neighbor/linked_cells.hpp>
#include <grains/simulation.hpp>
#include <limits>
#include <memory>
#include <string>

#include "grains_test.hpp"
#include "step/pile.hpp"

namespace file_test_non_finite {

using namespace grains;
using test::PaperTriplet;

namespace {
/// Gravity, except that at its `at`-th call it writes NaN (or infinity) into one quantity of
/// stored body `body`.
struct Poison {
  enum What { force, torque, velocity, position } what = force;
  std::size_t at = 0, body = 0;
  double value = std::numeric_limits<double>::quiet_NaN();
  std::shared_ptr<std::size_t> calls = std::make_shared<std::size_t>(0);
  void validate() const {}
  double potential_energy(const BodyArrays&) const { return 0.0; }
  void add_forces(BodyArrays& b) const {
    if ((*calls)++ != at) return;
    switch (what) {
      case force:
        b.fy[body] = value;
        break;
      case torque:
        b.tz[body] = value;
        break;
      case velocity:
        b.vx[body] = value;
        break;
      case position:
        b.z[body] = value;
        break;
    }
  }
};
}  // namespace

TEST_CASE("a non-finite value stops the run in the step it appears, naming body and quantity",
          "[step][reliability]") {
  const HertzMindlin law = test::pile_law();
  const int n = 27;
  struct Case {
    Poison::What what;
    double value;
    const char* name;
    std::size_t steps_done;  // when the run stops
  };
  // A force or torque is caught in the kick that would use it, a velocity written into the state
  // in the kick after it, a position in the next drift (step 102, before it places a sphere).
  for (const Case c :
       {Case{Poison::force, std::numeric_limits<double>::quiet_NaN(), "force", 100},
        Case{Poison::torque, std::numeric_limits<double>::infinity(), "torque", 100},
        Case{Poison::velocity, std::numeric_limits<double>::quiet_NaN(), "velocity", 100},
        Case{Poison::position, -std::numeric_limits<double>::infinity(), "position", 101}}) {
    INFO(c.name);
    Simulation<PaperTriplet, HertzMindlin, LinkedCells, BoxWalls, Gravity, Poison> s{
        law, LinkedCells{}, BoxWalls{.lower = {0, 0, 0}, .upper = test::pile_box(n)},
        Gravity{{0, 0, -2e5}}, Poison{.what = c.what, .at = 101, .body = 5, .value = c.value}};
    test::place_pile(s, n, test::shuffled_cells(n));  // stored along the curve: not in this order
    s.initialize();                                   // the first force evaluation is call 0
    s.run(100);                                       // calls 1 ... 100: nothing yet
    REQUIRE(s.step_count() == 100);
    std::string message;
    try {
      s.run(10);
    } catch (const NonFiniteState& e) {
      message = e.what();
    }
    REQUIRE(s.step_count() == c.steps_done);
    // The poisoned body, as add_particle numbered it: the one the state shows non-finite.
    const auto& B = s.bodies();
    int poisoned = -1, count = 0;
    for (int i = 0; i < n; ++i) {
      const double v = c.what == Poison::force      ? B.fy[i]
                       : c.what == Poison::torque   ? B.tz[i]
                       : c.what == Poison::velocity ? B.vx[i]
                                                    : B.z[i];
      if (!std::isfinite(v)) {
        poisoned = i;
        ++count;
      }
    }
    REQUIRE(count == 1);
    REQUIRE(poisoned != 5);  // stored place 5 is another particle: the message must map it
    const std::string expected = std::string("the ") + c.name + " of particle " +
                                 std::to_string(poisoned) + " is not finite at step " +
                                 std::to_string(c.steps_done + 1);
    REQUIRE_THAT(message, grains_test::contains(expected));
  }
}

TEST_CASE("a Simulation built with its default constructor validates its policies",
          "[step][reliability]") {
  // A default HertzMindlin has no material (Y = 0): refused when the scene is built.
  REQUIRE_THROWS_WITH((Simulation<PaperTriplet, HertzMindlin>{}),
                      grains_test::contains("HertzMindlin"));
  Simulation<PaperTriplet, Gravity> fine;  // a valid default
  REQUIRE(fine.body_count() == 0);
  // A parameter changed through policy<P>() after the constructor checked it: refused by
  // initialize(), before any work.
  fine.policy<Gravity>().acceleration.x() = std::numeric_limits<double>::infinity();
  fine.set_time_step(1e-9);
  REQUIRE_THROWS_WITH(fine.initialize(),
                      grains_test::contains("grains::Gravity: acceleration must be finite"));
}

TEST_CASE("a body kicked past the tunnelling speed mid-run is stopped, named, with the safe step",
          "[step][reliability]") {
  // At step 101 a field sets one body moving 4 smallest radii per step (a kick no contact has
  // seen yet): the next drift stops the run (UnsafeTimeStep) before the body can pass through
  // another, naming it, its speed and a step that would move it 0.1 radii.
  const int n = 27;
  Simulation<PaperTriplet, HertzMindlin, LinkedCells, BoxWalls, Gravity, Poison> s{
      test::pile_law(), LinkedCells{}, BoxWalls{.lower = {0, 0, 0}, .upper = test::pile_box(n)},
      Gravity{{0, 0, -2e5}}, Poison{.what = Poison::velocity, .at = 101, .body = 5, .value = 0.0}};
  test::place_pile(s, n, test::shuffled_cells(n));
  s.initialize();
  const double r_min = 1e-7;  // the paper triplet's small spheres
  s.policy<Poison>().value = 4.0 * r_min / s.time_step();
  s.run(100);
  std::string message;
  double safe_dt = 0.0;
  try {
    s.run(10);
  } catch (const UnsafeTimeStep& e) {
    message = e.what();
    safe_dt = e.limit().max_dt;
  }
  REQUIRE(s.step_count() == 101);  // stopped in step 102's drift
  // The safe step is 0.1 r_min over the speed of the fastest body, the kicked one.
  const auto& B = s.bodies();
  double fastest = 0.0;
  for (int i = 0; i < n; ++i)
    fastest =
        std::max(fastest, std::sqrt(B.vx[i] * B.vx[i] + B.vy[i] * B.vy[i] + B.vz[i] * B.vz[i]));
  REQUIRE(fastest > 3.0 * r_min / s.time_step());
  REQUIRE(safe_dt == Approx(0.1 * r_min / fastest).epsilon(1e-12));
  REQUIRE_THAT(message, grains_test::contains("no tunnelling"));
  REQUIRE_THAT(message, grains_test::contains(" moves at step 102 at "));
}

TEST_CASE("an expected impact beyond Hertz's small strain is refused before the first step",
          "[step][reliability]") {
  const int n = 9;
  HertzMindlin law = test::pile_law();
  law.max_overlap_ratio = 0.1;  // the default
  Simulation<PaperTriplet, HertzMindlin, LinkedCells, BoxWalls, Gravity> s{
      law, LinkedCells{}, BoxWalls{.lower = {0, 0, 0}, .upper = test::pile_box(n)},
      Gravity{{0, 0, -9.81}}};
  test::place_pile(s, n);  // sets an expected impact speed of 6 m/s: 0.49 R* for this material
  REQUIRE_THROWS_AS(s.initialize(), ImpactBeyondModel);
  REQUIRE_THROWS_WITH(s.initialize(), grains_test::contains("max_overlap_ratio = 0.1"));
  s.set_expected_impact_speed(0.5);  // 0.1 R* needs below about 1.3 m/s here
  s.initialize();
  REQUIRE(s.time() == 0.0);
}

}  // namespace file_test_non_finite
