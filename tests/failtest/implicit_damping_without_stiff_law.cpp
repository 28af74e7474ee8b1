// GRAINS_EXPECT_ERROR: this scene's law has none
// grains::ImplicitDamping in a scene whose contact law cannot leave its damping to it: refused at
// compile time (the control gives it HertzMindlin, which can).
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/contact/implicit_damping.hpp>
#include <grains/simulation.hpp>

#include "../core/test_policies.hpp"

int main() {
#ifdef GRAINS_FAILTEST_CONTROL
  grains::Simulation<grains::test::Ball, grains::HertzMindlin, grains::ImplicitDamping> sim;
#else
  grains::Simulation<grains::test::Ball, grains::test::FakeContact, grains::ImplicitDamping> sim;
#endif
  return static_cast<int>(sim.body_count());
}
