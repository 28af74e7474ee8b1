// Time-step safety: refused before the first step with the limiting term, its value and a safe
// step; faster impacts than expected caught during the run.
#include <cmath>
#include <grains/boundary/box_walls.hpp>
#include <grains/boundary/gravity.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/simulation.hpp>

#include "grains_test.hpp"
#include "step/particles.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_time_step {

using namespace grains;
using namespace grains::test;

namespace {
using TripletScene = Simulation<PaperTriplet, HertzMindlin, BoxWalls, Gravity>;

/// A few triplets of the paper's scene: 8 x 8 x 24 um box, one per 0.8 um cell, at rest.
void fill(TripletScene& sim) {
  for (int k = 0; k < 4; ++k) {
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.7 * k, Eigen::Vector3d(1, 2, 3).normalized()));
    sim.add_particle(PaperTriplet{}, {0.4e-6 + 0.8e-6 * k, 0.4e-6, 0.4e-6 + 0.8e-6 * (29 - k)}, q);
  }
}
HertzMindlin paper_law(std::optional<double> gamma_n, std::optional<double> e) {
  return HertzMindlin{.young_modulus = 1e8,
                      .poisson_ratio = 0.3,
                      .friction = 0.3,
                      .gamma_n = gamma_n,
                      .restitution = e};
}
const BoxWalls paper_box{.lower = {0, 0, 0}, .upper = {8e-6, 8e-6, 24e-6}};
}  // namespace

TEST_CASE("the paper's literal gamma_n = 5e-4 s at dt = 1e-9 s is refused by the damping limit",
          "[step][time-step]") {
  TripletScene sim{paper_law(5e-4, std::nullopt), paper_box, Gravity{}};
  fill(sim);
  sim.set_time_step(1e-9);
  try {
    sim.initialize();
    FAIL("an explicit step 1e-9 s cannot integrate gamma_n = 5e-4 s");
  } catch (const UnsafeTimeStep& e) {
    const std::string what = e.what();
    INFO(what);
    REQUIRE(e.limit().term.find("damping limit") != std::string::npos);
    REQUIRE(what.find("gamma_n = 0.0005 s") != std::string::npos);
    REQUIRE(what.find("use dt <=") != std::string::npos);
    // Independent estimate of the limit: 0.07 m* / c (explicit stability alone: 2 m* / c) with
    // c = 2 gamma_n E* sqrt(R* d_max) for two triplets (m* = m/2) on their large spheres (R* = b/2)
    // at the expected impact speed.
    const double m = PaperTriplet{}.mass() / 2, R = 1e-7, es = 1e8 / (2 * (1 - 0.09));
    const double v = sim.expected_impact_speed();
    const double dm = std::pow(15 * m * v * v / (16 * es * std::sqrt(R)), 0.4);
    const double lim = 0.07 * m / (2 * 5e-4 * es * std::sqrt(R * dm));
    REQUIRE(e.limit().max_dt == Approx(lim).epsilon(1e-9));
    REQUIRE(e.limit().max_dt < 1e-3 * 1e-9);
    REQUIRE(sim.step_count() == 0);
  }
  // The step it names is accepted.
  TripletScene ok{paper_law(5e-4, std::nullopt), paper_box, Gravity{}};
  fill(ok);
  ok.set_time_step(ok.time_step_limit().max_dt);
  REQUIRE_NOTHROW(ok.initialize());
}

TEST_CASE(
    "with a restitution the paper's dt = 1e-9 s is accepted; the expected impact is a fall "
    "across the box",
    "[step][time-step]") {
  TripletScene sim{paper_law(std::nullopt, 0.5), paper_box, Gravity{}};
  fill(sim);
  REQUIRE(sim.expected_impact_speed() == Approx(std::sqrt(2 * 9.81 * 24e-6)).epsilon(1e-12));
  sim.set_time_step(1e-9);
  REQUIRE_NOTHROW(sim.initialize());
  const TimeStepLimit lim = sim.time_step_limit();
  INFO(lim.term << ": " << lim.detail << " -> " << lim.max_dt);
  REQUIRE(lim.max_dt >= 1e-9);
  REQUIRE(lim.max_dt <= 1.2e-9);
  // Twice the step is refused, naming the contact duration or the Rayleigh time.
  TripletScene twice{paper_law(std::nullopt, 0.5), paper_box, Gravity{}};
  fill(twice);
  twice.set_time_step(2e-9);
  REQUIRE_THROWS_AS(twice.initialize(), UnsafeTimeStep);
}

TEST_CASE("an impact faster than the step was checked for stops the run at its first contact step",
          "[step][time-step]") {
  using Sim = Simulation<SolidSphere, HertzMindlin>;
  Sim sim{paper_law(std::nullopt, 0.8)};
  const double r = 1e-7, v = 2.0;
  sim.add_particle(SolidSphere{r}, {0, 0, 0}, Eigen::Quaterniond::Identity(), {0.5 * v, 0, 0});
  sim.add_particle(SolidSphere{r}, {2.2 * r, 0, 0}, Eigen::Quaterniond::Identity(),
                   {-0.5 * v, 0, 0});
  sim.set_expected_impact_speed(0.002);  // a thousand times too slow
  sim.set_time_step(sim.time_step_limit().max_dt);
  sim.initialize();
  try {
    sim.run(1000);
    FAIL("the 2 m/s impact needs a shorter step than 0.002 m/s");
  } catch (const UnsafeTimeStep& e) {
    INFO(e.what());
    REQUIRE(e.limit().term.find("Hertz contact duration") != std::string::npos);
    REQUIRE(std::string(e.what()).find("at impact speed 2") != std::string::npos);
    REQUIRE(e.limit().max_dt < sim.time_step());
  }
}

TEST_CASE("bad time-step input", "[step][time-step][validation]") {
  Simulation<SolidSphere, HertzMindlin> sim{paper_law(std::nullopt, 0.8)};
  REQUIRE_THROWS_AS(sim.set_expected_impact_speed(-1.0), std::invalid_argument);
  REQUIRE_THROWS_WITH(sim.initialize(), grains_test::contains("set_time_step"));
}

}  // namespace file_test_time_step
