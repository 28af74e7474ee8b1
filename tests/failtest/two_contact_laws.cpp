// GRAINS_EXPECT_ERROR: at most one ContactLaw may be given
#include <grains/simulation.hpp>

#include "../core/test_policies.hpp"

int main() {
#ifdef GRAINS_FAILTEST_CONTROL
  grains::Simulation<grains::test::Ball, grains::test::FakeContact> sim;
#else
  grains::Simulation<grains::test::Ball, grains::test::FakeContact, grains::test::OtherFakeContact>
      sim;
#endif
  return static_cast<int>(sim.body_count());
}
