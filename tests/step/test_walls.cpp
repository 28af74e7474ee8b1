// Walls and gravity through the full step: wall impacts, an incline, a clump coming to rest.
#include <cmath>
#include <grains/boundary/box_walls.hpp>
#include <grains/boundary/gravity.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/simulation.hpp>

#include "grains_test.hpp"
#include "step/particles.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_walls {

using namespace grains;
using namespace grains::test;

namespace {
// Millimetre grains of a soft material, so that the tests need few steps; nothing below depends
// on the scale except through the dimensionless groups the assertions are written in.
HertzMindlin soft(double e, double mu) {
  return HertzMindlin{.young_modulus = 1e7, .poisson_ratio = 0.3, .friction = mu, .restitution = e};
}
}  // namespace

TEST_CASE("a sphere bouncing on a wall: Hertz duration with m* = m, R* = R, and restitution e",
          "[step][walls]") {
  // The wall is the same material: E* = Y / (2 (1 - nu^2)) as between two spheres.
  for (double e : {1.0, 0.6}) {
    const double r = 1e-3, v = 0.1;
    const SolidSphere ball{r, 2500};
    Simulation<SolidSphere, HertzMindlin, BoxWalls> sim{
        soft(e, 0.3), BoxWalls{.lower = {-0.01, -0.01, 0.0}, .upper = {0.01, 0.01, 0.02}}};
    sim.add_particle(ball, {0, 0, r * 1.01}, Eigen::Quaterniond::Identity(), {0, 0, -v});
    sim.set_expected_impact_speed(v);
    sim.set_time_step(0.25 * sim.time_step_limit().max_dt);
    double t0 = -1, t1 = -1, g_prev = sim.bodies().z[0] - r;
    while (t1 < 0 && sim.step_count() < 100000) {
      sim.step();
      const double g = sim.bodies().z[0] - r;
      if (t0 < 0 && g < 0) t0 = sim.time() - sim.time_step() * g / (g - g_prev);
      if (t0 >= 0 && g >= 0) t1 = sim.time() - sim.time_step() * g / (g - g_prev);
      g_prev = g;
    }
    sim.run(2);
    const double m = ball.mass(), es = 1e7 / (2 * (1 - 0.09));
    const double tc = 2.868 * std::pow(m * m / (r * es * es * v), 0.2);
    INFO("e = " << e << " duration " << t1 - t0 << " analytic (elastic) " << tc);
    if (e == 1.0) REQUIRE(std::abs((t1 - t0) - tc) <= 0.01 * tc);
    REQUIRE(sim.bodies().vz[0] == Approx(e * v).epsilon(0.01));
  }
}

TEST_CASE("a clump on an incline sticks below atan(mu) and slides with g (sin - mu cos) above",
          "[step][walls][friction]") {
  const double mu = 0.3, g = 9.81;
  const Tetra tetra{1e-3, 2500};
  for (double factor : {0.8, 1.2}) {
    const double th = factor * std::atan(mu);
    const Eigen::Vector3d n(-std::sin(th), 0.0, std::cos(th));      // incline normal
    const Eigen::Vector3d down(-std::cos(th), 0.0, -std::sin(th));  // downhill along the plane
    Simulation<Tetra, HertzMindlin, PlaneWalls, Gravity> sim{
        soft(0.3, mu), PlaneWalls{{Plane{n, 0.0}}}, Gravity{{0, 0, -g}}};
    const Eigen::Quaterniond q(Eigen::AngleAxisd(-th, Eigen::Vector3d::UnitY()));  // z onto n
    sim.add_particle(tetra, n * (tetra.rest_height() + 1e-3 * tetra.r), q);
    sim.set_expected_impact_speed(0.05);
    sim.set_time_step(sim.time_step_limit().max_dt);
    const double settle = 0.05, span = 0.2;
    sim.run(static_cast<std::size_t>(settle / sim.time_step()));
    const Eigen::Vector3d x1 = sim.bodies().position(0), v1 = sim.bodies().velocity(0);
    const double t1 = sim.time();
    sim.run(static_cast<std::size_t>(span / sim.time_step()));
    const Eigen::Vector3d x2 = sim.bodies().position(0), v2 = sim.bodies().velocity(0);
    const double t2 = sim.time();
    REQUIRE(sim.wall_contact_count() == 3);
    if (factor < 1.0) {
      INFO("stick: moved " << (x2 - x1).norm() << " m, speed " << v2.norm());
      REQUIRE((x2 - x1).norm() <= 1e-6 * tetra.r);
      REQUIRE(v2.norm() <= 1e-6 * std::sqrt(g * tetra.r));
    } else {
      const double a = (v2 - v1).dot(down) / (t2 - t1);
      const double expected = g * (std::sin(th) - mu * std::cos(th));
      INFO("slide: acceleration " << a << " expected " << expected);
      REQUIRE(a == Approx(expected).epsilon(0.01));
      // Friction dissipates mu m g cos(th) per unit sliding distance.
      const double e_before = sim.energy().dissipated_friction;
      const Eigen::Vector3d x3 = sim.bodies().position(0);
      sim.run(static_cast<std::size_t>(0.05 / sim.time_step()));
      const double dist = (sim.bodies().position(0) - x3).dot(down);
      REQUIRE(sim.energy().dissipated_friction - e_before ==
              Approx(mu * tetra.mass() * g * std::cos(th) * dist).epsilon(0.01));
    }
  }
}

TEST_CASE("a clump dropped tilted onto the floor comes to rest without creep", "[step][walls]") {
  // Anisotropic inertia and no rotation policy named: the scene runs grains::DefaultRotation.
  using Sim = Simulation<FlatTriangle, HertzMindlin, BoxWalls, Gravity>;
  static_assert(Sim::uses_default_rotation);
  const FlatTriangle tri{1e-3, 2500};
  const double g = 9.81;
  Sim sim{soft(0.5, 0.5), BoxWalls{.lower = {-0.02, -0.02, 0.0}, .upper = {0.02, 0.02, 0.04}},
          Gravity{{0, 0, -g}}};
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 0.4, 0).normalized()));
  sim.add_particle(tri, {0.001, -0.002, 3 * tri.r}, q);
  sim.set_expected_impact_speed(0.3);
  sim.set_time_step(sim.time_step_limit().max_dt);
  sim.run(static_cast<std::size_t>(0.3 / sim.time_step()));
  REQUIRE(sim.wall_contact_count() == 3);
  const Eigen::Vector3d x1 = sim.bodies().position(0);
  const Eigen::Quaterniond q1 = sim.bodies().orientation(0);
  const double e1 = sim.energy().total();
  sim.run(static_cast<std::size_t>(0.5 / sim.time_step()));
  const auto E = sim.energy();
  const double scale = tri.mass() * g * tri.r;  // the energy scale of the problem
  INFO("drift " << (sim.bodies().position(0) - x1).norm() << " m, kinetic " << E.kinetic());
  // At rest on three feet: each carries m g / 3 at the Hertz overlap (m g / 3 / (4/3 E*
  // sqrt(r)))^{2/3}.
  const double es = 1e7 / (2 * (1 - 0.09));
  const double overlap =
      std::pow(tri.mass() * g / 3.0 / (4.0 / 3.0 * es * std::sqrt(tri.r)), 2.0 / 3.0);
  REQUIRE(tri.r - sim.bodies().z[0] == Approx(overlap).epsilon(1e-6));
  REQUIRE((sim.bodies().position(0) - x1).norm() <= 1e-7 * tri.r);
  REQUIRE(sim.bodies().orientation(0).angularDistance(q1) <= 1e-7);
  REQUIRE(E.kinetic() <= 1e-12 * scale);
  // No energy gained while at rest.
  REQUIRE(E.total() <= e1 + 1e-9 * scale);
}

TEST_CASE("particles outside the walls or overlapping at the start are refused",
          "[step][validation]") {
  using Sim = Simulation<SolidSphere, HertzMindlin, BoxWalls>;
  const SolidSphere ball{1e-3, 2500};
  const BoxWalls box{.lower = {0, 0, 0}, .upper = {0.01, 0.01, 0.01}};
  {
    Sim sim{soft(0.5, 0.3), box};
    sim.add_particle(ball, {0.005, 0.005, 0.0005});  // overlaps the floor
    sim.set_time_step(1e-6);
    REQUIRE_THROWS_WITH(sim.initialize(), grains_test::contains("overlaps wall 4"));
  }
  {
    Sim sim{soft(0.5, 0.3), box};
    sim.add_particle(ball, {0.005, 0.005, 0.02});  // above the ceiling
    sim.set_time_step(1e-6);
    REQUIRE_THROWS_WITH(sim.initialize(), grains_test::contains("lies outside wall"));
  }
  {
    Sim sim{soft(0.5, 0.3), box};
    sim.add_particle(ball, {0.005, 0.005, 0.005});
    sim.add_particle(ball, {0.0065, 0.005, 0.005});  // centres 1.5 r apart
    sim.set_time_step(1e-6);
    REQUIRE_THROWS_WITH(sim.initialize(), grains_test::contains("overlap at the start"));
    REQUIRE(sim.step_count() == 0);
  }
  {
    // Accepted overlaps are accepted, spheres at one point are not (no contact normal exists).
    Sim sim{soft(0.5, 0.3), box};
    sim.add_particle(ball, {0.005, 0.005, 0.005});
    sim.add_particle(ball, {0.0065, 0.005, 0.005});
    sim.set_time_step(1e-6);
    sim.accept_initial_overlaps(true);
    REQUIRE_NOTHROW(sim.initialize());
    Sim same{soft(0.5, 0.3), box};
    same.add_particle(ball, {0.005, 0.005, 0.005});
    same.add_particle(ball, {0.003, 0.003, 0.003});
    same.add_particle(ball, {0.005, 0.005, 0.005});
    same.set_time_step(1e-6);
    same.accept_initial_overlaps(true);
    REQUIRE_THROWS_WITH(
        same.initialize(),
        grains_test::contains("particles 0 and 2 have coincident primary spheres") &&
            grains_test::contains("no contact normal"));
  }
  REQUIRE_THROWS_WITH((BoxWalls{.lower = {0, 0, 0}, .upper = {1, -1, 1}}.validate()),
                      grains_test::contains("upper must exceed lower"));
}

TEST_CASE("for_each_contact: two spheres stacked on the floor carry m g and 2 m g",
          "[step][walls]") {
  // At rest, the Eq. 5 damping vanishes and statics fixes every normal force: the upper sphere
  // pushes on the lower with its weight, the floor carries both. Friction and damping on, so the
  // stack must settle first; an off-axis start makes the contacts oblique while it does.
  const double r = 1e-3, g = 9.81;
  const SolidSphere ball{r, 2500};
  Simulation<SolidSphere, HertzMindlin, BoxWalls, Gravity> sim{
      soft(0.5, 0.3), BoxWalls{.lower = {-0.01, -0.01, 0.0}, .upper = {0.01, 0.01, 0.02}},
      Gravity{{0, 0, -g}}};
  sim.add_particle(ball, {0, 0, r * 1.001});
  sim.add_particle(ball, {0, 0, 3.01 * r});
  sim.set_expected_impact_speed(0.1);
  sim.set_time_step(sim.time_step_limit().max_dt);
  sim.run(static_cast<std::size_t>(0.5 / sim.time_step()));
  const double w = ball.mass() * g;
  int pairs = 0, walls = 0;
  std::array<Eigen::Vector3d, 2> total{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  sim.for_each_contact([&](const ContactView& c) {
    total[c.body_i] += c.force;
    if (c.wall()) {
      ++walls;
      CHECK(c.body_i == 0);
      CHECK(c.body_j == ContactView::no_body);
      CHECK(c.normal.z() == 1.0);
      CHECK(c.normal_force() == Approx(2 * w).epsilon(1e-6));
      // The middle of the overlap: the sphere reaches δ below the wall plane z = 0.
      CHECK(c.point.z() == Approx(-0.5 * c.overlap).epsilon(1e-12));
    } else {
      ++pairs;
      total[c.body_j] -= c.force;
      // The pair's normal points from j to i; the force on i pushes it away from j.
      const double up = c.body_i == 1 ? 1.0 : -1.0;
      CHECK(up * c.normal.z() == Approx(1.0).epsilon(1e-9));
      CHECK(c.normal_force() == Approx(w).epsilon(1e-6));
      CHECK(c.overlap > 0.0);
    }
  });
  CHECK(pairs == 1);
  CHECK(walls == 1);
  CHECK(pairs == static_cast<int>(sim.contact_count()));
  CHECK(walls == static_cast<int>(sim.wall_contact_count()));
  // The contact forces are all the non-gravity force the bodies feel.
  for (int i = 0; i < 2; ++i) {
    INFO("body " << i);
    CHECK((total[i] - (sim.bodies().force(i) + Eigen::Vector3d(0, 0, w))).norm() <= 1e-9 * w);
  }
}

TEST_CASE("contact and long-range accessors refuse a simulation that has not evaluated forces",
          "[step][validation]") {
  Simulation<SolidSphere, HertzMindlin, BoxWalls> sim{
      soft(0.5, 0.3), BoxWalls{.lower = {-0.01, -0.01, 0.0}, .upper = {0.01, 0.01, 0.02}}};
  sim.add_particle(SolidSphere{1e-3, 2500}, {0, 0, 0.005});
  CHECK_THROWS_WITH(sim.for_each_contact([](const ContactView&) {}),
                    grains_test::contains("initialize()"));
}

}  // namespace file_test_walls
