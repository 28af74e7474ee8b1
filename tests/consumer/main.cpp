// A consumer of grains, built against the installed package and through add_subdirectory: a
// sphere in free fall checked against the analytic answer, the paper's triplet volume through the
// public API, and the SIMD lane width it was built with (the find_package build opts into
// grains::native); built without OpenMP, the refusal of threads.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <grains/analysis.hpp>
#include <grains/core/simd.hpp>
#include <grains/grains.hpp>
#include <stdexcept>

int main(int argc, char** argv) {
  using namespace grains;
  Simulation<Sphere, Gravity> sim{Gravity{.acceleration = {0, 0, -9.81}}};
  sim.add_particle(Sphere(1e-6, 2500.0), {0, 0, 1e-3});
  sim.set_time_step(1e-6);
  sim.run(1000);
  const double t = 1e-3;
  const double z = sim.bodies().z[0], expected = 1e-3 - 0.5 * 9.81 * t * t;
  std::printf("z(1 ms) = %.15g m, expected %.15g m\n", z, expected);

  const auto triplet = shapes::sigma2v_triplet(0.1e-6, 0.2e-6, 0.225e-6, 2.0 * M_PI / 3.0);
  const Clump<3> clump(triplet, 1672.91);
  std::printf("triplet volume = %.6g m^3 (paper: 39.85e-21 m^3)\n", clump.volume());
  std::printf("SIMD contact lanes: %zu doubles\n", simd::width<simd::Double>);
  const bool ok =
      std::abs(z - expected) <= 1e-12 * 1e-3 && std::abs(clump.volume() - 39.85e-21) <= 0.01e-21;
  // Built without OpenMP (argument "no-openmp"): one thread, and more are refused.
  bool threads_ok = true;
  if (argc > 1 && std::strcmp(argv[1], "no-openmp") == 0) {
    threads_ok = !parallel::available && sim.threads() == 1;
    try {
      sim.set_threads(2);
      threads_ok = false;
    } catch (const std::invalid_argument& e) {
      std::printf("set_threads(2) refused: %s\n", e.what());
    }
  }
  return ok && threads_ok ? 0 : 1;
}
