// GRAINS_EXPECT_ERROR: at most one RotationIntegrator may be given
#include <grains/simulation.hpp>

#include "../core/test_policies.hpp"

namespace {
struct OtherRotation : grains::test::FakeRotation {};
}  // namespace

int main() {
#ifdef GRAINS_FAILTEST_CONTROL
  grains::Simulation<grains::test::Dumbbell, grains::test::FakeRotation> sim;
#else
  grains::Simulation<grains::test::Dumbbell, grains::test::FakeRotation, OtherRotation> sim;
#endif
  return static_cast<int>(sim.body_count());
}
