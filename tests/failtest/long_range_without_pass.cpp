// GRAINS_EXPECT_ERROR: needs its pass: #include <grains/passes/long_range_pass.hpp>
// A long-range potential of the user's own, its header without the pass that runs it: refused
// naming the include (the control includes it).
#include <grains/concepts/long_range_potential.hpp>
#include <grains/particle/sphere.hpp>
#include <grains/simulation.hpp>
#ifdef GRAINS_FAILTEST_CONTROL
#include <grains/passes/long_range_pass.hpp>
#endif

struct Harmonic {
  double cutoff() const { return 1e-3; }
  grains::LongRangePair pair(double, double) const { return {}; }
  grains::TimeStepLimit time_step_limit(double, double) const { return {"test", 1.0, "test"}; }
  void validate() const {}
};

int main() {
  grains::Simulation<grains::Sphere, Harmonic> sim{Harmonic{}};
  sim.set_time_step(1e-6);
  sim.initialize();
}
