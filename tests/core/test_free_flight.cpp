// Free flight under gravity against the analytic parabola x(t) = x0 + v0 t + g t^2 / 2.
#include <cmath>
#include <grains/boundary/gravity.hpp>
#include <grains/rotation/isotropic.hpp>
#include <grains/simulation.hpp>

#include "grains_test.hpp"
#include "test_policies.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_free_flight {

using namespace grains;
using namespace grains::test;

TEST_CASE("free flight under gravity follows the parabola", "[core][free-flight]") {
  // Velocity Verlet is exact for a constant force: the error is rounding only, so the bound is a
  // few ulps of the largest length in the problem per step.
  const Eigen::Vector3d g(0.3, -0.2, -9.81);
  const Eigen::Vector3d x0(1.0, 2.0, 30.0), v0(0.7, 1.1, 4.0);
  const double dt = 1e-3;
  const int steps = 2000;
  Simulation<Ball, Gravity> sim{Gravity{g}};
  sim.add_particle(Ball{}, x0, Eigen::Quaterniond::Identity(), v0);
  sim.set_time_step(dt);
  double worst = 0.0;
  for (int n = 1; n <= steps; ++n) {
    sim.step();
    const double t = n * dt;
    const Eigen::Vector3d x = x0 + v0 * t + 0.5 * g * t * t;
    const Eigen::Vector3d v = v0 + g * t;
    worst = std::max(worst, (sim.bodies().position(0) - x).norm() / x0.norm());
    REQUIRE((sim.bodies().velocity(0) - v).norm() <= 1e-12 * v.norm() * n);
  }
  REQUIRE(worst <= 1e-13);
  REQUIRE(sim.time() == Approx(steps * dt));
  // Energy: kinetic + potential conserved to rounding.
  const double e0 = 0.5 * 2.0 * v0.squaredNorm() - 2.0 * g.dot(x0);
  REQUIRE(std::abs(sim.energy().total() - e0) <= 1e-12 * std::abs(e0));
}

TEST_CASE("SI micro-grain scale gives the same dimensionless trajectory", "[core][free-flight]") {
  // A 0.1 um grain (m ~ 1e-17 kg) and a 1 m boulder fall identically: no absolute thresholds.
  for (double scale : {1e-7, 1.0}) {
    const double m = 1672.91 * 4.0 / 3.0 * M_PI * scale * scale * scale;
    Simulation<Ball, Gravity> sim{Gravity{}};
    sim.add_particle(Ball{m, scale}, Eigen::Vector3d(0, 0, 100 * scale));
    const double dt = std::sqrt(scale) * 1e-4;
    sim.set_time_step(dt);
    sim.run(100);
    const double t = 100 * dt;
    const double z = 100 * scale - 0.5 * 9.81 * t * t;
    REQUIRE(std::abs(sim.bodies().z[0] - z) <= 1e-13 * 100 * scale);
  }
}

TEST_CASE("an isotropic body spins at constant world omega, orientation turns exactly",
          "[core][free-flight]") {
  Simulation<Ball> sim;
  const Eigen::Vector3d w(0.0, 0.0, 1.0);
  sim.add_particle(Ball{}, {0, 0, 0}, Eigen::Quaterniond::Identity(), {0, 0, 0}, w);
  sim.set_time_step(0.01);
  sim.run(100);
  // omega = (0,0,1) rad/s for 1 s turns the body by 1 rad about z.
  const Eigen::Quaterniond expected(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()));
  REQUIRE(sim.bodies().orientation(0).angularDistance(expected) <= 1e-13);
  REQUIRE((sim.bodies().omega_world(0) - w).norm() == 0.0);
}

TEST_CASE("the isotropic drift is the exact exponential for turns up to 64 rad",
          "[core][rotation]") {
  // Independent answer: Eigen's angle-axis rotation composed with the start orientation.
  const Eigen::Quaterniond q0(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()));
  for (double angle : {1e-12, 1e-6, 1e-3, 0.01, 0.5, 1.0, 3.0, 10.0, 30.0, 64.0}) {
    BodyArrays b;
    b.resize(1);
    b.ix[0] = b.iy[0] = b.iz[0] = 1e-30;  // micro-grain scale: the turn does not depend on it
    const Eigen::Vector3d w = Eigen::Vector3d(0.3, -0.7, 0.2).normalized() * angle;
    b.set_omega_world(0, w);
    b.set_orientation(0, q0);
    rot::isotropic_kick_drift(b, 0.0, 1.0);  // no kick: the turn alone
    const Eigen::Quaterniond exact =
        Eigen::Quaterniond(Eigen::AngleAxisd(angle, w.normalized())) * q0;
    // Rounding grows with the number of half-turns folded into the series (five doublings).
    REQUIRE(b.orientation(0).angularDistance(exact) <= 64 * 2.2e-16 * std::max(1.0, angle));
    REQUIRE(std::abs(b.orientation(0).norm() - 1.0) <= 4 * 2.2e-16);
    REQUIRE((b.omega_body(0) - exact.conjugate() * w).norm() <= 64 * 2.2e-16 * angle);
  }
}

}  // namespace file_test_free_flight
