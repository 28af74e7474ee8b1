// GRAINS_EXPECT_ERROR: models no grains policy concept
#include <grains/boundary/gravity.hpp>
#include <grains/simulation.hpp>

#include "../core/test_policies.hpp"

int main() {
#ifdef GRAINS_FAILTEST_CONTROL
  grains::Simulation<grains::test::Ball, grains::Gravity> sim;
#else
  grains::Simulation<grains::test::Ball, grains::Gravity, grains::test::NotAPolicy> sim;
#endif
  return static_cast<int>(sim.body_count());
}
