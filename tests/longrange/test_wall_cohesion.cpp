// grains::WallCohesion (Eq. 9 between a body and its mirror image in each wall plane) against Eq.
// 9 written out here, finite differences of its energy, a body held by a wall in a Simulation, and
// bad input.
#include <cmath>
#include <grains/boundary/box_walls.hpp>
#include <grains/boundary/wall_cohesion.hpp>
#include <grains/concepts/field.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/longrange/coarse_lennard_jones.hpp>
#include <grains/neighbor/linked_cells.hpp>
#include <grains/particle/sphere.hpp>
#include <grains/rotation/implicit_quaternion_leapfrog.hpp>
#include <grains/simulation.hpp>

#include "eq9.hpp"
#include "grains_test.hpp"

namespace file_test_wall_cohesion {

using namespace grains;

static_assert(Field<WallCohesion>);

namespace {

using grains_test::eq9;

constexpr double eps = 3.1e-20, R = 3.15e-7;

WallCohesion field() {
  WallCohesion w;
  w.potential = {.epsilon = eps, .effective_radius = R};
  w.spheres_per_body = 3.0;
  w.lower = Eigen::Vector3d(0.0, 0.0, 0.0);
  w.upper = Eigen::Vector3d(8e-6, 8e-6, 8e-6);
  return w;
}

BodyArrays one_body(const Eigen::Vector3d& x) {
  BodyArrays b;
  b.resize(1);
  b.x[0] = x.x();
  b.y[0] = x.y();
  b.z[0] = x.z();
  b.mass[0] = 1e-17;
  return b;
}

}  // namespace

TEST_CASE("wall cohesion is Eq. 9 at twice the wall distance, along each wall's normal",
          "[longrange][walls]") {
  const WallCohesion w = field();
  // h in and around the window R_eff < h < 1.5 R_eff of the x = 0 wall; y and z mid-box (no other
  // wall near).
  for (double h : {0.9 * R, 1.01 * R, 1.1 * R, 1.25 * R, 1.49 * R, 1.6 * R}) {
    INFO("h / R_eff = " << h / R);
    BodyArrays b = one_body({h, 4e-6, 4e-6});
    w.add_forces(b);
    CHECK(b.fx[0] == Approx(eq9(2.0 * h, 3.0, eps, R)).epsilon(1e-12).margin(1e-30));
    CHECK(b.fy[0] == 0.0);
    CHECK(b.fz[0] == 0.0);
    // The upper wall the same way, the force turned.
    BodyArrays c = one_body({4e-6, 4e-6, 8e-6 - h});
    w.add_forces(c);
    CHECK(c.fz[0] == Approx(-eq9(2.0 * h, 3.0, eps, R)).epsilon(1e-12).margin(1e-30));
  }
  // Inside the window the force draws the body to the wall (Eq. 9's window is attractive).
  BodyArrays b = one_body({1.2 * R, 4e-6, 4e-6});
  w.add_forces(b);
  CHECK(b.fx[0] < 0.0);
}

TEST_CASE("wall cohesion's energy is the integral of its force: F = -dV/dh, V continuous",
          "[longrange][walls]") {
  const WallCohesion w = field();
  const auto V = [&](double h) { return w.potential_energy(one_body({h, 4e-6, 4e-6})); };
  for (double h : {1.05 * R, 1.2 * R, 1.4 * R}) {
    const double dh = 1e-6 * R;
    BodyArrays b = one_body({h, 4e-6, 4e-6});
    w.add_forces(b);
    CHECK(-(V(h + dh) - V(h - dh)) / (2.0 * dh) == Approx(b.fx[0]).epsilon(1e-6));
  }
  CHECK(V(1.6 * R) == 0.0);                                              // beyond the window
  CHECK(V(1.5 * R * (1.0 - 1e-12)) == Approx(0.0).margin(1e-12 * eps));  // continuous at its edges
  CHECK(V(0.5 * R) == Approx(V(R * (1.0 + 1e-12))).epsilon(1e-9));
  CHECK(V(0.5 * R) < 0.0);
}

TEST_CASE(
    "a sphere in the window of a wall is drawn to it in a Simulation, with the energy balanced",
    "[longrange][walls]") {
  // One sphere of 0.2 µm radius at rest 1.3 R_eff from the x = 0 wall, no gravity: the field alone
  // draws it in until it touches (h = 0.2 µm); kinetic energy gained = potential energy lost.
  const double r = 0.2e-6, rho = 1672.91;
  WallCohesion w = field();
  HertzMindlin law{.young_modulus = 1e8, .poisson_ratio = 0.3, .friction = 0.3};
  law.restitution = 0.5;
  Simulation<Sphere, HertzMindlin, ImplicitQuaternionLeapfrog, LinkedCells, BoxWalls, WallCohesion>
      sim{law, ImplicitQuaternionLeapfrog{}, LinkedCells{}, BoxWalls{w.lower, w.upper}, w};
  sim.add_particle(Sphere(r, rho), Eigen::Vector3d(1.3 * R, 4e-6, 4e-6));
  sim.set_expected_impact_speed(0.05);
  sim.set_time_step(5e-10);
  sim.initialize();
  const double e0 = sim.energy().total();
  sim.run(4000);
  CHECK(sim.bodies().vx[0] < 0.0);
  const double k = sim.energy().kinetic();
  CHECK(k > 0.0);
  CHECK(std::abs(sim.energy().total() - e0) < 1e-6 * k);
}

TEST_CASE("wall cohesion refuses bad parameters naming them", "[longrange][walls][errors]") {
  WallCohesion w = field();
  w.spheres_per_body = 0.0;
  CHECK_THROWS_WITH(w.validate(), Catch::Contains("spheres_per_body"));
  w = field();
  w.upper = w.lower;
  CHECK_THROWS_WITH(w.validate(), Catch::Contains("upper > lower"));
  w = field();
  w.potential.effective_radius = -1.0;
  CHECK_THROWS_WITH(w.validate(), Catch::Contains("effective_radius"));
}

}  // namespace file_test_wall_cohesion
