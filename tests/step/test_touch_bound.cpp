// The contact pass's touch bound (ContactPass::touch_test): a listed pair is tested only where
// its spheres' paths since its last test could have closed or opened its gap; it may never miss a
// contact. Checked against an independent test of every pair of spheres, step by step.
#include <algorithm>
#include <cmath>
#include <grains/boundary/box_walls.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/neighbor/linked_cells.hpp>
#include <grains/simulation.hpp>
#include <random>
#include <set>
#include <utility>

#include "grains_test.hpp"
#include "step/particles.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_touch_bound {

using namespace grains;
using namespace grains::test;

namespace {
HertzMindlin soft() {
  return HertzMindlin{.young_modulus = 1e9,
                      .poisson_ratio = 0.3,
                      .friction = 0.3,
                      .restitution = 0.5,
                      .max_overlap_ratio = 0.25};
}
using SpherePairs = std::set<std::pair<std::uint32_t, std::uint32_t>>;
/// The sphere pairs of different bodies that overlap now, from the positions alone (user
/// numbering: body b's spheres are b * per_body ...).
SpherePairs overlapping(const SphereArrays& S, std::size_t per_body) {
  SpherePairs out;
  for (std::uint32_t a = 0; a < S.size(); ++a)
    for (std::uint32_t b = a + 1; b < S.size(); ++b) {
      if (a / per_body == b / per_body) continue;
      const double dx = S.x[a] - S.x[b], dy = S.y[a] - S.y[b], dz = S.z[a] - S.z[b];
      const double reach = S.radius[a] + S.radius[b];
      if (dx * dx + dy * dy + dz * dz < reach * reach) out.insert({a, b});
    }
  return out;
}
/// The sphere pairs the step evaluated.
template <class Sim>
SpherePairs evaluated(const Sim& sim) {
  SpherePairs out;
  sim.for_each_contact([&](const ContactView& c) {
    if (!c.wall()) out.insert(std::minmax(c.sphere_i, c.sphere_j));
  });
  return out;
}
}  // namespace

TEST_CASE(
    "a pair closing at the largest speed the step is checked for is caught the step it touches",
    "[step][touch_bound]") {
  // Two spheres head-on at the largest closing speed the step is checked for (set_expected_
  // impact_speed, which sets the step), each at half of it, or just under the drift's limit
  // (tunnelling_fraction x the radius a step) where that is lower. Without a neighbour search
  // every pair is listed for the whole run, so only the bound decides when the pair is tested.
  // The start gap puts the first overlap at step `hit`, mid-step.
  const double r = 1e-3, impact = 5.0;
  const SolidSphere ball{r, 2500};
  for (int hit : {1, 2, 7, 40, 300}) {
    Simulation<SolidSphere, HertzMindlin> sim{soft()}, probe{soft()};
    probe.add_particle(ball, {-2 * r, 0, 0});
    probe.add_particle(ball, {2 * r, 0, 0});
    probe.set_expected_impact_speed(impact);
    const double dt = probe.time_step_limit().max_dt;
    sim.set_expected_impact_speed(impact);
    sim.set_time_step(dt);
    const double v = std::min(0.5 * impact, 0.099 * r / dt), closing = 2.0 * v * dt;
    const double gap = (hit - 0.5) * closing;
    sim.add_particle(ball, {-r - 0.5 * gap, 0, 0}, Eigen::Quaterniond::Identity(), {v, 0, 0});
    sim.add_particle(ball, {r + 0.5 * gap, 0, 0}, Eigen::Quaterniond::Identity(), {-v, 0, 0});
    INFO("closing " << closing / r << " r a step");
    for (int n = 1; n <= hit; ++n) {
      sim.step();
      const double d = sim.bodies().x[1] - sim.bodies().x[0];
      INFO("hit " << hit << " step " << n << " centre distance / 2r " << d / (2 * r));
      REQUIRE((d < 2 * r) == (n == hit));  // free flight until then: the set-up's own arithmetic
      REQUIRE(sim.contact_count() == (n == hit ? 1u : 0u));
    }
  }
}

TEST_CASE("spinning, colliding clumps: every overlapping pair is evaluated at every step",
          "[step][touch_bound]") {
  // Tetrahedra of four spheres on a lattice, random velocities and spins (the spheres' own speed
  // from the spin about as large as the centre's), in a box: thousands of contacts begin and end.
  // At every step the evaluated pairs are exactly the overlapping ones, with all pairs listed (the
  // bound alone) and with linked cells and a wide skin (few rebuilds, so the bound decides between
  // them); past full_test_interval evaluations (a path restart).
  const Tetra tetra{1e-3, 2500};
  const double pitch = 4.6e-3;
  const int nx = 4, ny = 3, nz = 3;
  const Eigen::Vector3d box(nx * pitch, ny * pitch, nz * pitch);
  const auto run = [&]<class Sim>(Sim& sim) {
    std::mt19937 rng(7);
    std::normal_distribution<double> g;
    for (int i = 0; i < nx * ny * nz; ++i) {
      const Eigen::Vector3d x(((i % nx) + 0.5) * pitch, ((i / nx % ny) + 0.5) * pitch,
                              ((i / (nx * ny)) + 0.5) * pitch);
      const Eigen::Quaterniond q(Eigen::Vector4d(g(rng), g(rng), g(rng), g(rng)).normalized());
      const Eigen::Vector3d v = 1.2 * Eigen::Vector3d(g(rng), g(rng), g(rng));
      const Eigen::Vector3d w = 1000.0 * Eigen::Vector3d(g(rng), g(rng), g(rng));
      sim.add_particle(tetra, x, q, v, w);
    }
    sim.set_expected_impact_speed(6.0);
    sim.set_time_step(sim.time_step_limit().max_dt);
    std::size_t onsets = 0, checked = 0;
    SpherePairs before;
    for (int n = 0; n < 6000; ++n) {
      sim.step();
      const SpherePairs now = overlapping(sim.spheres(), Tetra::sphere_count);
      INFO("step " << n + 1);
      REQUIRE(evaluated(sim) == now);
      for (const auto& p : now) onsets += before.count(p) == 0;
      checked += now.size();
      before = now;
    }
    INFO("contacts begun " << onsets << ", contact-steps checked " << checked);
    REQUIRE(onsets >= 100);
  };
  SECTION("every pair listed") {
    Simulation<Tetra, HertzMindlin, BoxWalls> sim{soft(),
                                                  BoxWalls{.lower = {0, 0, 0}, .upper = box}};
    run(sim);
  }
  SECTION("linked cells, a skin of two radii") {
    Simulation<Tetra, HertzMindlin, LinkedCells, BoxWalls> sim{
        soft(), LinkedCells{VerletSkin{.skin = 2e-3}}, BoxWalls{.lower = {0, 0, 0}, .upper = box}};
    run(sim);
  }
}

}  // namespace file_test_touch_bound
