// GRAINS_EXPECT_ERROR: needs the contact passes: #include <grains/passes/contact_passes.hpp>
// A contact law of the user's own, its header without the passes that run it: refused naming the
// include (the control includes it).
#include <grains/concepts/contact_law.hpp>
#include <grains/particle/sphere.hpp>
#include <grains/simulation.hpp>
#ifdef GRAINS_FAILTEST_CONTROL
#include <grains/passes/contact_passes.hpp>
#endif

struct Elastic {
  struct History {};
  grains::ContactForce force(const grains::ContactPoint& p, History&, double) const {
    return {1.0 * p.overlap * p.normal, 0.0, 0.0, 0.0};
  }
  grains::TimeStepLimit time_step_limit(const grains::ContactScale&) const {
    return {"test", 1.0, "test"};
  }
  void validate() const {}
};

int main() {
  grains::Simulation<grains::Sphere, Elastic> sim{Elastic{}};
  return static_cast<int>(sim.body_count());
}
