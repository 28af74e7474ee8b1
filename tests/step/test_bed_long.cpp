// A dense bed of clumps held for 1e6 steps: no creep, no energy gain (a separate, longer test).
#include <cmath>
#include <grains/boundary/box_walls.hpp>
#include <grains/boundary/gravity.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/neighbor/linked_cells.hpp>
#include <grains/simulation.hpp>
#include <random>

#include "grains_test.hpp"
#include "step/particles.hpp"

namespace file_test_bed_long {

using namespace grains;
using namespace grains::test;

TEST_CASE("a settled bed of clumps held for 1e6 steps neither creeps nor gains energy",
          "[step][bed][long]") {
  // Eight flat triangles (anisotropic: grains::DefaultRotation) settle into a narrow box, then
  // the bed is held for a million steps.
  const FlatTriangle tri{1e-3, 2500};
  const double g = 9.81;
  using Sim = Simulation<FlatTriangle, HertzMindlin, LinkedCells, BoxWalls, Gravity>;
  // The soft material's 0.5 m/s impacts overlap 0.12 R*, a little past the small-strain default.
  Sim sim{HertzMindlin{.young_modulus = 1e7,
                       .poisson_ratio = 0.3,
                       .friction = 0.5,
                       .restitution = 0.3,
                       .max_overlap_ratio = 0.2},
          LinkedCells{}, BoxWalls{.lower = {0, 0, 0}, .upper = {9e-3, 9e-3, 40e-3}},
          Gravity{{0, 0, -g}}};
  std::mt19937 rng(11);
  std::normal_distribution<double> n01;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Quaterniond q(
        Eigen::Vector4d(n01(rng), n01(rng), n01(rng), n01(rng)).normalized());
    sim.add_particle(
        tri, {(k % 2 ? 2.2e-3 : 6.7e-3), ((k / 2) % 2 ? 2.2e-3 : 6.7e-3), 3e-3 + 4.4e-3 * (k / 4)},
        q);
  }
  sim.set_expected_impact_speed(0.5);
  sim.set_time_step(sim.time_step_limit().max_dt);
  const double scale = 8 * tri.mass() * g * tri.r;  // energy scale of the bed
  // Settle until the kinetic energy is negligible.
  std::size_t settle = 0;
  do {
    sim.run(20000);
    settle += 20000;
  } while (sim.energy().kinetic() > 1e-20 * scale && settle < 2000000);
  INFO("settled after " << settle << " steps, kinetic " << sim.energy().kinetic() / scale
                        << " of m g r");
  REQUIRE(sim.energy().kinetic() <= 1e-20 * scale);
  REQUIRE(sim.contact_count() >= 6);

  const auto x0 = sim.bodies();
  const auto e0 = sim.energy();
  double worst_kinetic = 0.0;
  for (int chunk = 0; chunk < 50; ++chunk) {
    sim.run(20000);
    worst_kinetic = std::max(worst_kinetic, sim.energy().kinetic());
  }
  REQUIRE(sim.step_count() >= settle + 1000000);
  const auto e1 = sim.energy();
  double drift = 0.0, turn = 0.0;
  for (std::size_t b = 0; b < sim.body_count(); ++b) {
    drift = std::max(drift, (sim.bodies().position(b) - x0.position(b)).norm());
    turn = std::max(turn, sim.bodies().orientation(b).angularDistance(x0.orientation(b)));
  }
  INFO("drift " << drift / tri.r << " r, turn " << turn << " rad, energy change "
                << (e1.total() - e0.total()) / scale << " of 8 m g r, worst kinetic "
                << worst_kinetic / scale);
  REQUIRE(drift <= 1e-9 * tri.r);
  REQUIRE(turn <= 1e-9);
  REQUIRE(worst_kinetic <= 1e-14 * scale);
  REQUIRE(e1.total() - e0.total() <= 1e-12 * scale);
  REQUIRE(e1.kinetic() + e1.potential() <= e0.kinetic() + e0.potential() + 1e-12 * scale);
}

}  // namespace file_test_bed_long
