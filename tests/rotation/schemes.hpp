#pragma once
// The rotation schemes under test, and helpers shared by the rotation tests.
#include <Eigen/Geometry>
#include <grains/drivers/rigid_body_run.hpp>
#include <grains/rotation/default.hpp>
#include <grains/rotation/explicit_euler.hpp>
#include <grains/rotation/fincham_leapfrog.hpp>
#include <grains/rotation/implicit_quaternion_leapfrog.hpp>
#include <grains/rotation/no_squish.hpp>

namespace grains_test {

/// The paper's scheme in fixed-count mode (3 iterations, the notes' finding), as its own type.
struct IqaFixed3 : grains::ImplicitQuaternionLeapfrog {
  IqaFixed3() {
    mode = grains::IterationMode::fixed;
    fixed_iterations = 3;
  }
};

/// Largest |ω| Δt over a run is what the schemes' errors scale with.
inline Eigen::Quaterniond generic_orientation() {
  return Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, -0.5).normalized()));
}

}  // namespace grains_test
