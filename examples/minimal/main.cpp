// minimal: a complete grains scene in one file, without command-line flags. 36 Σ2v(2π/3)
// triplets (the paper's shape at 1e4 times its size: spheres of 1 and 2 mm radius), one per cell
// of a 3 x 3 x 4 lattice and turned at random, fall under gravity into a box with six walls
// (Hertz-Mindlin contacts, restitution 0.5, friction 0.3) and come to rest. It prints the packing
// fraction of the bed (docs/analysis.md) and where the energy gravity released went.
#include <cmath>
#include <cstdio>
#include <grains/analysis/packing_fraction.hpp>
#include <grains/grains.hpp>
#include <random>

int main() {
  using namespace grains;
  constexpr double a = 1e-3, b = 2e-3, d = 2.25e-3;  // small and large radius, bond [m]
  constexpr double edge = 2.0 * (b + 2.0 * a);       // lattice cell [m]
  constexpr int nx = 3, nz = 4;                      // triplets across and up
  constexpr double end_time = 0.4;                   // [s]; the bed is at rest from about 0.3 s
  const Eigen::Vector3d lower = Eigen::Vector3d::Zero(), upper(nx * edge, nx * edge, nz * edge);

  using Scene = Simulation<Clump<3>, HertzMindlin, LinkedCells, BoxWalls, Gravity>;
  Scene sim{
      HertzMindlin{.young_modulus = 1e9, .poisson_ratio = 0.3, .friction = 0.3, .restitution = 0.5},
      LinkedCells{}, BoxWalls{.lower = lower, .upper = upper},
      Gravity{.acceleration = {0.0, 0.0, -9.81}}};

  const Clump<3> triplet(shapes::sigma2v_triplet(a, b, d, 2.0 * M_PI / 3.0), 2500.0);  // [kg/m^3]
  std::mt19937_64 rng(1);
  std::normal_distribution<double> gauss;  // a normalised 4-D Gaussian is uniform on SO(3)
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < nx; ++j)
      for (int i = 0; i < nx; ++i) {
        const Eigen::Quaterniond q(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
        sim.add_particle(triplet, edge * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5),
                         q.normalized());
      }

  sim.set_time_step(sim.time_step_limit().max_dt);  // the largest step every policy accepts
  sim.initialize();
  const EnergyReport start = sim.energy();
  sim.run(static_cast<std::size_t>(std::ceil(end_time / sim.time_step())));
  const EnergyReport end = sim.energy();

  // phi in a virtual box 1.5 b inside the side walls and the floor, topped at the top layer.
  const auto phi = analysis::packing_fraction(sim.spheres(), sim.bodies(), {lower, upper},
                                              {.wall_inset = 1.5 * b});
  const double released = start.field_potential - end.field_potential;  // [J]
  std::printf("%zu triplets, %.3g s in %.3g s steps\n", sim.bodies().size(), sim.time(),
              sim.time_step());
  std::printf("packing fraction phi = %.4f, bed top at %.4g m\n", phi.phi, phi.top_layer_height);
  std::printf("gravity released %.4g J: kinetic %.2g, elastic %.2g, dissipated %.4f of it\n",
              released, end.kinetic() / released, end.elastic / released,
              end.dissipated() / released);
  std::printf("energy balance error = %.2g of the released energy\n",
              std::abs(end.total() - start.total()) / released);
}
