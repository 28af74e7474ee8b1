// The rotation schemes as policies of grains::Simulation: composition, the time-step refusal and
// torque-free rotation of an anisotropic body against the exact symmetric top.
#include <grains/simulation.hpp>

#include "core/test_policies.hpp"
#include "grains_test.hpp"
#include "rotation/exact_top.hpp"
#include "rotation/schemes.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_rotation_simulation {

using namespace grains;

TEMPLATE_TEST_CASE("a Simulation with a rotation policy turns a dumbbell like the exact top",
                   "[rotation][simulation]", DefaultRotation, NoSquish, FinchamLeapfrog) {
  // Dumbbell: I = (0.1, 0.6, 0.6), a symmetric top about body x.
  Simulation<test::Dumbbell, TestType> sim;
  const Eigen::Quaterniond q0 = grains_test::generic_orientation();
  const Eigen::Vector3d w_body(0.8, 0.3, -0.2);
  sim.add_particle(test::Dumbbell{}, Eigen::Vector3d::Zero(), q0, Eigen::Vector3d::Zero(),
                   q0 * w_body);
  sim.set_time_step(1e-3);
  sim.run(2000);
  // The exact top about x: relabel axes (x, y, z) -> (z, x, y), a cyclic (proper) rotation.
  const Eigen::Quaterniond P(
      Eigen::AngleAxisd(2 * M_PI / 3, Eigen::Vector3d(1, 1, 1).normalized()));
  const Eigen::Vector3d w_rel = P.conjugate() * w_body;
  const Eigen::Quaterniond exact =
      grains_test::symmetric_top(0.6, 0.1, w_rel, q0 * P, sim.time()) * P.conjugate();
  // Second order with |ω| dt ~ 1e-3 over 2 s: error ~ |ω|³ T dt² ~ 1e-6.
  CHECK(grains_test::angle_between(sim.bodies().orientation(0), exact) <= 1e-5);
  const Eigen::Vector3d L0 = q0 * Eigen::Vector3d(0.1, 0.6, 0.6).cwiseProduct(w_body);
  const Eigen::Vector3d L =
      sim.bodies().orientation(0) *
      sim.bodies().principal_moments(0).cwiseProduct(sim.bodies().omega_body(0));
  CHECK((L - L0).norm() <= 1e-5 * L0.norm());
  CHECK(sim.last_rotation_report().not_converged == 0);
  // The simulation keeps omega_world in step with the body-frame omega the scheme writes.
  CHECK((sim.bodies().omega_world(0) - sim.bodies().orientation(0) * sim.bodies().omega_body(0))
            .norm() <= 1e-14 * w_body.norm());
}

TEST_CASE("a Simulation refuses a step beyond the rotation scheme's bound",
          "[rotation][simulation]") {
  Simulation<test::Dumbbell, DefaultRotation> sim;
  sim.add_particle(test::Dumbbell{}, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity(),
                   Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 100.0));
  sim.set_time_step(0.01);
  CHECK_THROWS_AS(sim.initialize(), UnsafeTimeStep);
  CHECK_THROWS_WITH(sim.initialize(), grains_test::contains("implicit quaternion leapfrog"));
}

}  // namespace file_test_rotation_simulation
