// GRAINS_EXPECT_ERROR: need the checkpoint I/O: #include <grains/engine/scene_checkpoint.hpp>
// A program that saves a checkpoint without the checkpoint I/O's header (a scene parses without
// it): refused naming the include (the control includes it).
#include <grains/boundary/gravity.hpp>
#include <grains/particle/sphere.hpp>
#include <grains/simulation.hpp>
#ifdef GRAINS_FAILTEST_CONTROL
#include <grains/engine/scene_checkpoint.hpp>
#endif

void save(const grains::Simulation<grains::Sphere, grains::Gravity>& sim) {
  sim.save_checkpoint("scene.grains");
}
