// GRAINS_EXPECT_ERROR: turn with grains::DefaultRotation: #include <grains/rotation/default.hpp>
// An anisotropic particle of the user's own in a scene that names no rotation scheme, without
// the default scheme's header: refused naming the include (the control includes it).
#include <array>
#include <grains/particle/primary_sphere.hpp>
#include <grains/simulation.hpp>
#ifdef GRAINS_FAILTEST_CONTROL
#include <grains/rotation/default.hpp>
#endif

struct Rod {  // two spheres on the x axis
  static constexpr std::size_t sphere_count = 2;
  static constexpr bool isotropic = false;
  double mass() const { return 1e-3; }
  double bounding_radius() const { return 2e-3; }
  Eigen::Vector3d principal_moments() const { return {1e-9, 2e-9, 2e-9}; }
  std::array<grains::PrimarySphere, 2> body_spheres() const {
    return {grains::PrimarySphere{Eigen::Vector3d(-1e-3, 0, 0), 1e-3},
            grains::PrimarySphere{Eigen::Vector3d(1e-3, 0, 0), 1e-3}};
  }
};

int main() {
  grains::Simulation<Rod> sim;
  sim.set_time_step(1e-6);
  sim.initialize();
}
