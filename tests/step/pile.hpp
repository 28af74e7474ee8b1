#pragma once
// A pile scene for the step tests: paper triplets on a close lattice of 0.75 um cells (3 x 3 per
// layer) with random orientations and velocities, so that they collide at once and pile up on the
// floor under a strong gravity.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <grains/boundary/box_walls.hpp>
#include <grains/boundary/gravity.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/contact/implicit_damping.hpp>
#include <grains/neighbor/linked_cells.hpp>
#include <grains/rotation/implicit_quaternion_leapfrog.hpp>
#include <grains/simulation.hpp>
#include <memory>
#include <numeric>
#include <random>
#include <vector>

#include "step/particles.hpp"

namespace grains::test {

/// The piles' material: the paper's (Y = 1e8 Pa, nu = 0.3, friction 0.3, e = 0.5). Their impacts
/// (6 m/s under a strong gravity, and up to about 25 m/s out of the jammed start, so that contacts
/// form and end within few steps) overlap by half of R* and more, far beyond Hertz's small-strain
/// limit: these tests of the numerics (threads, order, checkpoints) accept that explicitly
/// (max_overlap_ratio), as a user must.
inline HertzMindlin pile_law() {
  return HertzMindlin{.young_modulus = 1e8,
                      .poisson_ratio = 0.3,
                      .friction = 0.3,
                      .restitution = 0.5,
                      .max_overlap_ratio = 10.0};
}

/// The box of a pile of `count` triplets (3 x 3 per layer, room above for count / 9 layers).
inline Eigen::Vector3d pile_box(int count) {
  return {2.25e-6, 2.25e-6, 1.0e-6 + 0.75e-6 * ((count + 8) / 9)};
}

/// A pile scene of contact law Law (no particles yet): triplets, the implicit quaternion
/// leapfrog, linked cells, the box of `count` triplets and a strong gravity (2e5 m/s^2).
/// Extra: more policies after the law (ImplicitDamping for a stiff law: stiff_pile_scene).
template <class Law, class... Extra>
using PileScene = Simulation<PaperTriplet, Law, Extra..., ImplicitQuaternionLeapfrog, LinkedCells,
                             BoxWalls, Gravity>;
template <class Law, class... Extra>
std::unique_ptr<PileScene<Law, Extra...>> pile_scene(const Law& law, int count) {
  return std::make_unique<PileScene<Law, Extra...>>(
      law, Extra{}..., ImplicitQuaternionLeapfrog{}, LinkedCells{},
      BoxWalls{.lower = {0, 0, 0}, .upper = pile_box(count)}, Gravity{{0, 0, -2e5}});
}
/// The pile with the stiff damping's implicit solve.
template <class Law>
auto stiff_pile_scene(const Law& law, int count) {
  return pile_scene<Law, ImplicitDamping>(law, count);
}

/// A paper triplet at x with orientation q lies within its 0.75 um lattice cell (so none overlaps
/// another or a wall at the start).
inline bool fits_cell(const Eigen::Quaterniond& q, const Eigen::Vector3d& x,
                      const Eigen::Vector3d& box) {
  for (const auto& s : PaperTriplet{}.body_spheres()) {
    const Eigen::Vector3d c = q * s.center;
    if ((c.array().abs() + s.radius).maxCoeff() >= 0.375e-6) return false;
    const Eigen::Vector3d w = x + c;
    if ((w.array() - s.radius).minCoeff() <= 0.0 || (box - w).minCoeff() <= s.radius) return false;
  }
  return true;
}

/// Adds triplet i (position, orientation, velocity) for each i of `order`, then sets the expected
/// impact speed of the piles (6 m/s) and half the safe step.
template <class Sim>
void add_in_order(Sim& sim, const std::vector<Eigen::Vector3d>& x,
                  const std::vector<Eigen::Quaterniond>& q, const std::vector<Eigen::Vector3d>& v,
                  const std::vector<int>& order) {
  for (const int i : order) sim.add_particle(PaperTriplet{}, x[i], q[i], v[i]);
  sim.set_expected_impact_speed(6.0);
  sim.set_time_step(0.5 * sim.time_step_limit().max_dt);
}

/// Adds `count` triplets to sim (lattice cell k gets a random orientation that fits it and a
/// velocity of about 1 m/s plus 1 m/s downwards), in the order `order` names the cells (cells in
/// lattice order when empty), and sets the expected impact speed and half the safe step.
template <class Sim>
void place_pile(Sim& sim, int count, std::vector<int> order = {}) {
  const Eigen::Vector3d box = pile_box(count);
  std::mt19937 rng(3);
  std::normal_distribution<double> g;
  std::vector<Eigen::Vector3d> x(count), v(count);
  std::vector<Eigen::Quaterniond> q(count);
  for (int i = 0; i < count; ++i) {
    x[i] = Eigen::Vector3d(0.375e-6 + 0.75e-6 * (i % 3), 0.375e-6 + 0.75e-6 * ((i / 3) % 3),
                           0.4e-6 + 0.75e-6 * (i / 9));
    do {  // an orientation that fits the lattice cell
      q[i] = Eigen::Quaterniond(Eigen::Vector4d(g(rng), g(rng), g(rng), g(rng)).normalized());
    } while (!fits_cell(q[i], x[i], box));
    v[i] = Eigen::Vector3d(g(rng), g(rng), g(rng) - 1.0);
  }
  if (order.empty()) {
    order.resize(count);
    std::iota(order.begin(), order.end(), 0);
  }
  add_in_order(sim, x, q, v, order);
}

/// Adds `count` triplets overlapping on a lattice of 0.45 um cells (3 x 3 per layer, from 0.6 um),
/// with random orientations and velocities of about 1 m/s, in the order `order` names the cells:
/// at t0 many contacts, which push the triplets apart while gravity packs them again. Accepts
/// the initial overlaps and sets the expected impact speed and half the safe step.
template <class Sim>
void place_jammed(Sim& sim, int count, const std::vector<int>& order) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g;
  std::vector<Eigen::Vector3d> x(count), v(count);
  std::vector<Eigen::Quaterniond> q(count);
  for (int i = 0; i < count; ++i) {
    x[i] = Eigen::Vector3d(0.6e-6 + 0.45e-6 * (i % 3), 0.6e-6 + 0.45e-6 * ((i / 3) % 3),
                           0.6e-6 + 0.45e-6 * (i / 9));
    q[i] = Eigen::Quaterniond(Eigen::Vector4d(g(rng), g(rng), g(rng), g(rng)).normalized());
    v[i] = Eigen::Vector3d(g(rng), g(rng), g(rng));
  }
  sim.accept_initial_overlaps(true);
  add_in_order(sim, x, q, v, order);
}

/// A random order of n cells (fixed seed).
inline std::vector<int> shuffled_cells(int n, unsigned seed = 11) {
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), std::mt19937(seed));
  return order;
}

}  // namespace grains::test
