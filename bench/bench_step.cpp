// ns per full DEM step per triplet (contacts through linked cells, walls, gravity, rotation by
// grains::DefaultRotation), for a dilute cloud and a packed bed of the paper's triplets
// (3000 and 30000), the packed bed with and without the Eq. 9 long-range policy, and the
// neighbour rebuild per triplet. Paper's material, e = 0.5, dt from the library's limits.
//
// Dilute cloud: triplets on a cubic lattice of pitch 2 um, random orientations, random velocities
// of 0.02 m/s, gravity 9.81 m/s^2. Packed bed: the same at pitch 0.6 um in a box 8 layers high,
// 3000 triplets settled once under a strong gravity (2e5 m/s^2, so that it packs in 3e4 steps; the
// per-step cost does not depend on g) and timed under that gravity; larger beds are copies of it
// side by side. Counters: contacts (sphere-sphere + wall) per triplet, sphere contacts per triplet
// as LAMMPS counts them (2 x touching sphere pairs of different triplets / N), so the density can
// be compared with the paper's bed and LAMMPS's, and the heap bytes per triplet of the packed
// simulation; and the packed bed of two materials (grains::Materials), at random and by halves.
// BM_StepPacked and BM_StepDilute also estimate the bytes their step streams (streamed_bytes);
// the stiff damping's benchmarks (Eq. 5 implicit) time the bed and settled 4 x 4-cell columns
// 30 and 120 paper cells deep (deep_column) with the solve's iterations per step.
#include <benchmark/benchmark.h>
#include <malloc.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <grains/boundary/box_walls.hpp>
#include <grains/boundary/gravity.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/contact/implicit_damping.hpp>
#include <grains/contact/materials.hpp>
#include <grains/contact/parts/rolling_spring_dashpot.hpp>
#include <grains/contact/parts/twisting_spring_dashpot.hpp>
#include <grains/longrange/coarse_lennard_jones.hpp>
#include <grains/neighbor/linked_cells.hpp>
#include <grains/shapes/sigma2v_triplet.hpp>
#include <grains/simulation.hpp>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "../tests/step/particles.hpp"
#include "packed_bed.hpp"

namespace {

using grains::bench::Layout;
using grains::bench::load_layout;
using grains::bench::save_layout;
using grains::test::PaperTriplet;
// The benchmark beds' law (packed_bed.hpp; bench_mpi's bed has it too).
const grains::HertzMindlin& law = grains::bench::bed_law;
constexpr double r_eff = 3.15e-7;

double lj_epsilon_zeta10() {  // LJ force at 2 R_eff = 10 triplet weights
  const double sigma = std::pow(2.0, -5.0 / 6.0) * r_eff, s = sigma / (2 * r_eff);
  return 10 * PaperTriplet{}.mass() * 9.81 /
         (3 * 24.0 / sigma * std::abs(2 * std::pow(s, 13) - std::pow(s, 7)));
}

Layout layout(std::size_t n, double pitch, int layers = 0) {
  int nx = static_cast<int>(std::ceil(std::cbrt(static_cast<double>(n) / 3.0)));
  if (layers > 0) nx = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n) / layers)));
  const int ny = nx, nz = static_cast<int>((n + nx * ny - 1) / (nx * ny));
  Layout L;
  L.box = Eigen::Vector3d(nx * pitch, ny * pitch, nz * pitch);
  std::mt19937 rng(42);
  std::normal_distribution<double> g;
  const auto sph = PaperTriplet{}.body_spheres();
  std::vector<std::array<Eigen::Vector3d, 3>> placed;
  auto world = [&](const Eigen::Vector3d& x, const Eigen::Quaterniond& q) {
    std::array<Eigen::Vector3d, 3> w;
    for (int k = 0; k < 3; ++k) w[k] = x + q * sph[k].center;
    return w;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const int a = static_cast<int>(i % nx), b = static_cast<int>((i / nx) % ny),
              c = static_cast<int>(i / (nx * ny));
    const Eigen::Vector3d x((a + 0.5) * pitch, (b + 0.5) * pitch, (c + 0.5) * pitch);
    Eigen::Quaterniond q;
    std::array<Eigen::Vector3d, 3> w;
    for (int tries = 0;; ++tries) {
      q = Eigen::Quaterniond(Eigen::Vector4d(g(rng), g(rng), g(rng), g(rng)).normalized());
      w = world(x, q);
      bool ok = true;
      for (int k = 0; k < 3 && ok; ++k) {  // inside the box
        const Eigen::Vector3d lo = w[k].array() - sph[k].radius, hi = w[k].array() + sph[k].radius;
        ok = lo.minCoeff() > 0 && (L.box - hi).minCoeff() > 0;
      }
      // Neighbours on the lattice placed before: the previous cell in x, the row below, the layer
      // below.
      for (std::size_t j : {i - 1, i - nx, i - nx - 1, i - nx + 1, i - nx * ny, i - nx * ny - 1,
                            i - nx * ny + 1, i - nx * ny - nx, i - nx * ny + nx}) {
        if (!ok || j >= i) continue;
        for (int k = 0; k < 3 && ok; ++k)
          for (int l = 0; l < 3 && ok; ++l)
            ok = (w[k] - placed[j][l]).norm() > 1.0001 * (sph[k].radius + sph[l].radius);
      }
      if (ok) break;
      if (tries > 10000) throw std::runtime_error("bench_step: lattice too tight");
    }
    placed.push_back(w);
    L.x.push_back(x);
    L.q.push_back(q);
    L.v.push_back(0.02 * Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized());
  }
  return L;
}

constexpr double strong_g = grains::bench::bed_gravity;  // [m/s^2]

/// The scene of Sim on layout L (its contact law `contact_law`, then `extra` policies), warmed up
/// for `warm` steps; material(i, x) sets body i's material where the law has several.
template <class Sim, class Law, class Material, class... P>
std::unique_ptr<Sim> make_with(const Law& contact_law, Material&& material, const Layout& L,
                               double g, bool overlaps, std::size_t warm, grains::BodyOrder order,
                               bool energies, P... extra) {
  auto sim = std::make_unique<Sim>(contact_law, extra..., grains::LinkedCells{},
                                   grains::BoxWalls{.lower = {0, 0, 0}, .upper = L.box},
                                   grains::Gravity{{0, 0, -g}});
  sim->set_body_order(order);
  sim->set_energy_tracking(energies);
  for (std::size_t i = 0; i < L.x.size(); ++i) {
    sim->add_particle(PaperTriplet{}, L.x[i], L.q[i], L.v[i]);
    if constexpr (Sim::has_materials) sim->set_material(i, material(i, L.x[i]));
  }
  sim->accept_initial_overlaps(overlaps);
  sim->set_expected_impact_speed(grains::bench::bed_impact_speed);
  sim->set_time_step(sim->time_step_limit().max_dt);
  sim->run(warm);
  return sim;
}
template <class Sim, class... P>
std::unique_ptr<Sim> make(const Layout& L, double g, bool overlaps, std::size_t warm,
                          grains::BodyOrder order, P... extra) {
  return make_with<Sim>(
      law, [](std::size_t, const Eigen::Vector3d&) { return 0u; }, L, g, overlaps, warm, order,
      true, extra...);
}

using Plain = grains::Simulation<PaperTriplet, grains::HertzMindlin, grains::LinkedCells,
                                 grains::BoxWalls, grains::Gravity>;
/// The same scene with the stiff damping's implicit solve.
using Stiff = grains::Simulation<PaperTriplet, grains::HertzMindlin, grains::ImplicitDamping,
                                 grains::LinkedCells, grains::BoxWalls, grains::Gravity>;

constexpr std::size_t bed_tile = grains::bench::bed_triplets;

// GRAINS_BENCH_BED=file keeps the settled bed in a file (written when missing, read when
// present), so that alternated runs of two builds time the same bed and skip the settling; the
// deep columns go beside it (file.column30, file.column120).
const char* bed_file() { return std::getenv("GRAINS_BENCH_BED"); }
bool load_bed(Layout& L) { return bed_file() && load_layout(bed_file(), bed_tile, L); }
void save_bed(const Layout& L) {
  if (bed_file()) save_layout(bed_file(), L);
}
/// The bodies of sim, as add_particle() numbered them, as a layout in `box`.
template <class Sim>
Layout settled(const Sim& sim, const Eigen::Vector3d& box) {
  Layout L;
  L.box = box;
  const grains::BodyArrays& B = sim.bodies();
  for (std::size_t i = 0; i < B.size(); ++i) {
    L.x.push_back(B.position(i));
    L.q.push_back(B.orientation(i));
    L.v.push_back(B.velocity(i));
  }
  return L;
}

/// The packed bed of n triplets (a multiple of bed_tile): one bed of bed_tile triplets settled
/// once, and for larger n copies of it side by side in x and y (the walls between copies removed;
/// every sphere was at least its radius from them, so copies do not overlap). Kept for all
/// benchmarks of that size.
const Layout& packed(std::size_t n) {
  static std::map<std::size_t, Layout> cache;
  auto it = cache.find(n);
  if (it != cache.end()) return it->second;
  if (n % bed_tile != 0)
    throw std::invalid_argument("bench_step: packed beds come in multiples of 3000 triplets");
  if (n == bed_tile) {
    Layout L;
    if (!load_bed(L)) {
      L = layout(n, 0.6e-6, 8);
      for (auto& v : L.v) v.setZero();
      auto sim = make<Plain>(L, strong_g, false, 30000, grains::BodyOrder::as_added);
      L = settled(*sim, L.box);
      save_bed(L);
    }
    return cache.emplace(n, std::move(L)).first->second;
  }
  return cache.emplace(n, grains::bench::side_by_side(packed(bed_tile), n / bed_tile))
      .first->second;
}

/// The paper's cell, 2 (b + 2a) = 0.8 um: triplet_packing puts one triplet in each (--cells).
constexpr double paper_cell =
    2.0 * (grains::shapes::paper_triplet::b + 2.0 * grains::shapes::paper_triplet::a);
/// Explicit steps in which a stacked column (deep_column) closes its seams, then settles.
constexpr std::size_t column_fall_steps = 45000, column_settle_steps = 25000;

/// A settled column of 4 x 4 paper cells (3.2 um square) holding as many triplets as
/// `triplet_packing --cells 4,4,depth`, 16 x depth, at rest under the bed's gravity. Poured from
/// the lattice it would take several times the bed's settling steps and land faster than the
/// 2 m/s the step is checked for, so it is built from the settled bed: the bed's triplets that lie
/// wholly inside a 3.2 um square at its centre, that cut stacked in copies, each raised by the
/// least height at which none of its spheres overlaps one of the copy below, the lowest 16 x depth
/// triplets kept, and explicit steps of the bed's law (column_fall_steps, column_settle_steps), in
/// which the copies close onto each other and every contact comes to carry the weight above it. The
/// stiff solve's iterations grow with the depth of the contact network (a Laplacian's condition
/// number), so this column, the bed's own packing and contact network at 16 x depth triplets and at
/// rest, is a fair deep one; it differs from a poured column only near the copies' seams. Kept like
/// the bed (bed_file).
const Layout& deep_column(std::size_t depth) {
  static std::map<std::size_t, Layout> cache;
  if (auto it = cache.find(depth); it != cache.end()) return it->second;
  const std::size_t n = 16 * depth;
  const std::string file = bed_file() ? bed_file() + (".column" + std::to_string(depth)) : "";
  Layout C;
  if (file.empty() || !load_layout(file, n, C)) {
    const Layout& bed = packed(bed_tile);
    const double side = 4 * paper_cell;
    const Eigen::Vector3d corner(0.5 * (bed.box.x() - side), 0.5 * (bed.box.y() - side), 0.0);
    const auto sph = PaperTriplet{}.body_spheres();
    Layout cut;  // the bed's triplets wholly inside the square, its corner moved to the origin
    std::vector<std::array<Eigen::Vector4d, 3>> balls;  // their spheres: centre, radius
    for (std::size_t i = 0; i < bed.x.size(); ++i) {
      std::array<Eigen::Vector4d, 3> b;
      bool inside = true;
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d c = bed.x[i] - corner + bed.q[i] * sph[k].center;
        const double r = sph[k].radius;
        inside = inside && c.x() > r && c.y() > r && c.x() < side - r && c.y() < side - r;
        b[k] << c, r;
      }
      if (!inside) continue;
      cut.x.push_back(bed.x[i] - corner);
      cut.q.push_back(bed.q[i]);
      cut.v.push_back(bed.v[i]);
      balls.push_back(b);
    }
    // The least rise that puts every sphere of the copy above clear of every sphere below.
    double rise = 0.0;
    for (const auto& lower : balls)
      for (const auto& upper : balls)
        for (const Eigen::Vector4d& a : lower)
          for (const Eigen::Vector4d& b : upper) {
            const double reach = 1.0001 * (a.w() + b.w()), h2 = (a - b).head<2>().squaredNorm();
            if (h2 < reach * reach)
              rise = std::max(rise, a.z() - b.z() + std::sqrt(reach * reach - h2));
          }
    Layout L;
    std::vector<std::size_t> order;
    for (std::size_t copy = 0; L.x.size() < n; ++copy)
      for (std::size_t i = 0; i < cut.x.size(); ++i) {
        L.x.push_back(cut.x[i] + Eigen::Vector3d(0, 0, rise * static_cast<double>(copy)));
        L.q.push_back(cut.q[i]);
        L.v.push_back(cut.v[i]);
        order.push_back(L.x.size() - 1);
      }
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return L.x[a].z() < L.x[b].z(); });
    order.resize(n);
    double top = 0.0;
    for (const std::size_t i : order) {
      C.x.push_back(L.x[i]);
      C.q.push_back(L.q[i]);
      C.v.push_back(L.v[i]);
      top = std::max(top, L.x[i].z());
    }
    C.box = Eigen::Vector3d(side, side, top + side);
    // The copies fall onto each other under a quarter of the bed's gravity (half the impact
    // speeds: under the whole of it the deepest column's came near the 2 m/s the step is checked
    // for), then settle under the whole.
    auto sim =
        make<Plain>(C, 0.25 * strong_g, true, column_fall_steps, grains::BodyOrder::space_filling);
    sim->policy<grains::Gravity>().acceleration = Eigen::Vector3d(0, 0, -strong_g);
    sim->run(column_settle_steps);
    C = settled(*sim, C.box);
    if (!file.empty()) save_layout(file, C);
  }
  return cache.emplace(depth, std::move(C)).first->second;
}

/// Bytes the allocator holds now (glibc mallinfo2: in-use heap plus mmapped blocks).
double heap_bytes() {
  const struct mallinfo2 m = mallinfo2();
  return static_cast<double>(m.uordblks + m.hblkhd);
}

using Cohesive = grains::Simulation<PaperTriplet, grains::HertzMindlin, grains::CoarseLennardJones,
                                    grains::LinkedCells, grains::BoxWalls, grains::Gravity>;

template <class Sim>
void run_steps(benchmark::State& state, Sim& sim, double heap_before = -1.0) {
  const std::size_t before = sim.rebuild_count();
  for (auto _ : state) sim.step();
  const double n = static_cast<double>(sim.body_count());
  state.counters["per_triplet_step"] = benchmark::Counter(
      n, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["contacts_per_triplet"] = (sim.contact_count() + sim.wall_contact_count()) / n;
  // As LAMMPS's compute contact/atom summed over atoms: both spheres of every touching pair of
  // different triplets count.
  state.counters["sphere_contacts_per_triplet"] =
      2.0 * static_cast<double>(sim.contact_count()) / n;
  if (heap_before >= 0.0) state.counters["bytes_per_triplet"] = (heap_bytes() - heap_before) / n;
  // The simulation's own threads (OMP_NUM_THREADS; Google Benchmark's `threads` stays 1).
  state.counters["omp_threads"] = sim.threads();
  state.counters["rebuilds_per_1000_steps"] = 1000.0 *
                                              static_cast<double>(sim.rebuild_count() - before) /
                                              static_cast<double>(state.iterations());
}

/// Bytes one step of the plain scene (Plain) moves between the core and memory, estimated from
/// the arrays its passes stream: every element a pass reads or writes counted once per pass (a
/// read-modify-write twice), gathered elements once (the cache serves their repeats), the list's
/// rebuilds (a few per thousand steps) and, on several threads, the share plans left out;
/// the sum of the passes' streams (docs/performance.md, "The roofline", has the table), for
/// `bodies` triplets, `listed` pairs of the sphere list, `contacts` touching sphere pairs and
/// `walls` sphere-wall contacts, each contact's history `history` bytes; the energy terms and
/// ledgers where `energies` (Simulation::set_energy_tracking).
double streamed_bytes(double bodies, double listed, double contacts, double walls, double history,
                      bool energies) {
  constexpr double d = 8.0, spheres = 3.0;     // bytes of a double, spheres of a triplet
  const double terms = energies ? 24.0 : 0.0;  // a contact's three energy terms
  // Per body, in doubles: two kicks (inv_mass, F, T and v read, v written: 13 each), the turns
  // (Cayley drift: q, nu read, q, omega written, 14; the kick: q, T, nu, I read, omega, nu
  // written, 19), two world omegas (q, omega read, world omega written: 10 each), the drift (x, v
  // read, x written: 9), sphere placement (q, x read; per sphere the body-frame offset read and
  // the centre written: 7 + 6 per sphere), force clearing (F, T: 6), gravity (m read, F read and
  // written: 7), the skin check (per sphere the centre and its anchor: 6), and where pairs are
  // listed the touch bound: the placement reads each old centre and reads and writes the sphere's
  // path, the test gathers the paths (6 per sphere; the centres of the few pairs it tests left
  // out).
  double per_body = d * (2 * 13 + 14 + 19 + 2 * 10 + 9 + 7 + 6 + 7 + spheres * (6 + 6));
  if (listed > 0) per_body += d * spheres * 6;
  if (contacts + walls > 0)
    // The blocks' gathered state (per sphere centre and radius, per body x, v, world omega) and
    // the gather (F and T read and written, 12; the energy ledger, the elastic energy written and
    // the two works read and written, 5; i_first, j_first and the walls' first: 12 bytes).
    per_body += d * (spheres * 4 + 9 + 12 + (energies ? 5 : 0)) + 12;
  // Per listed pair: the touch bound (the pair's two indices 8, its limit 8; the test, the flags
  // and the piece's list only where a pair is due or a piece changes: left out), J's gather (its
  // 48-byte entry of j_out, zeros where the pair does not touch).
  constexpr double per_listed = 8 + 8 + 48;
  // Per sphere contact: list_touching (the piece's entry and flag read, touching and was_active
  // written, its slot read and written, its slot before written: 22); the block (touching 4, was
  // 1, the slot before 4, the pair 8, reach, R*, m* 24, owners 8, J's place 4, the history read
  // in its old order and written in the new, I's and J's outputs 48 each: the force is kept in
  // I's; its three energy terms 24); the gather (touching 4, I's outputs 48, the energy terms 24).
  const double per_contact =
      22 + (4 + 1 + 4 + 8 + 24 + 8 + 4 + 2 * history + 2 * 48 + terms) + (4 + 48 + terms);
  // Per wall contact: the candidate and its plane 8, the flags 2, the history read and written,
  // the kept force 24, the outputs written and gathered 2 x 48 and the energy terms 2 x 24, the
  // placing 9.
  const double per_wall = 8 + 2 + 2 * history + 24 + 2 * 48 + 2 * terms + 9;
  return bodies * per_body + listed * per_listed + contacts * per_contact + walls * per_wall;
}
/// The counter bytes_per_triplet_step of a plain scene's step (streamed_bytes), and the listed
/// pairs per triplet it counts.
void stream_counters(benchmark::State& state, const Plain& sim) {
  const double n = static_cast<double>(sim.body_count()),
               listed = static_cast<double>(sim.policy<grains::LinkedCells>().pairs().size());
  state.counters["listed_pairs_per_triplet"] = listed / n;
  state.counters["bytes_per_triplet_step"] =
      streamed_bytes(n, listed, static_cast<double>(sim.contact_count()),
                     static_cast<double>(sim.wall_contact_count()),
                     sizeof(grains::HertzMindlin::History), sim.settings().energy_tracking) /
      n;
}

/// Warm-up steps before timing: 2000, fewer for the largest scenes (at most about 6e8
/// triplet-steps).
std::size_t warm_steps(std::size_t n, std::size_t steps) {
  return std::max<std::size_t>(20, std::min(steps, 600'000'000 / n));
}

void BM_StepDilute(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  auto sim = make<Plain>(layout(n, 2e-6), 9.81, false, warm_steps(n, 2000),
                         grains::BodyOrder::space_filling);
  run_steps(state, *sim);
  stream_counters(state, *sim);
}
/// The dilute cloud stored in lattice order (rows, then layers), as added.
void BM_StepDiluteAsAdded(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  auto sim =
      make<Plain>(layout(n, 2e-6), 9.81, false, warm_steps(n, 2000), grains::BodyOrder::as_added);
  run_steps(state, *sim);
}
/// The packed bed of state.range(0) triplets under the law `contact_law` of scene Sim, after 200
/// steps of it, timed with the heap counter; then after(sim) (more counters). energies: whether
/// the run tracks the contacts' energies (Simulation::set_energy_tracking).
template <class Sim, class Law, class After>
void packed_steps(benchmark::State& state, const Law& contact_law, After&& after,
                  bool energies = true) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const Layout& L = packed(n);
  const double heap = heap_bytes();
  auto sim = make_with<Sim>(
      contact_law, [](std::size_t, const Eigen::Vector3d&) { return 0u; }, L, strong_g, true,
      warm_steps(n, 200), grains::BodyOrder::space_filling, energies);
  run_steps(state, *sim, heap);
  after(*sim);
}
void BM_StepPacked(benchmark::State& state) {
  packed_steps<Plain>(state, law, [&](const Plain& sim) { stream_counters(state, sim); });
}
/// BM_StepPacked without the contacts' energies (set_energy_tracking(false)): the same
/// trajectory, without the energy terms' stores and the ledgers' sums.
void BM_StepPackedUntracked(benchmark::State& state) {
  packed_steps<Plain>(
      state, law, [&](const Plain& sim) { stream_counters(state, sim); }, false);
}
/// The packed bed with couples: the law's own composition (HertzMindlin::restitution_model(): the
/// same parts and settings) with a rolling resistance, Ai et al.'s model C at mu_r = 0.1
/// (contact::RollingSpringDashpot), and in BM_StepPackedRollingTwisting also Marshall's twisting
/// resistance damped at 0.3 of critical (contact::TwistingSpringDashpot), to compare with
/// BM_StepPacked. The step is the law's own limit; the counter couples_set_dt is 1 where a
/// couple's term set it (then the step is shorter than BM_StepPacked's), else 0 (the same step).
template <class Rolling, class Twisting>
auto with_couples(const Rolling& rolling, const Twisting& twisting) {
  const auto m = law.restitution_model();
  return grains::ContactModel<grains::contact::Hertz, grains::contact::Restitution,
                              grains::contact::MindlinDeresiewicz, Rolling, Twisting>{
      m.normal,
      m.damping,
      m.tangential,
      m.steps_per_contact,
      m.rayleigh_fraction,
      m.damping_resolution,
      m.max_overlap_ratio,
      m.clamp_normal_force,
      rolling,
      twisting};
}
const grains::contact::RollingSpringDashpot packed_rolling{.rolling_friction = 0.1};
template <class Law>
using Couples =
    grains::Simulation<PaperTriplet, Law, grains::LinkedCells, grains::BoxWalls, grains::Gravity>;
template <class Rolling, class Twisting>
void packed_couples(benchmark::State& state, const Rolling& rolling, const Twisting& twisting) {
  const auto couple_law = with_couples(rolling, twisting);
  using Sim = Couples<decltype(couple_law)>;
  packed_steps<Sim>(state, couple_law, [&](const Sim& sim) {
    const std::string term = sim.time_step_limit().term;
    state.counters["couples_set_dt"] =
        term.find("rolling") != std::string::npos || term.find("twisting") != std::string::npos;
  });
}
void BM_StepPackedRolling(benchmark::State& state) {
  packed_couples(state, packed_rolling, grains::contact::NoTwisting{});
}
void BM_StepPackedRollingTwisting(benchmark::State& state) {
  packed_couples(state, packed_rolling,
                 grains::contact::TwistingSpringDashpot{.damping_ratio = 0.3});
}
/// The packed bed with its triplets added in a random order (as random insertion gives them), to
/// show what the body order costs and what the library's reordering recovers: second argument 0
/// stores them as added, 1 along the space-filling curve (the default).
const Layout& shuffled(std::size_t n) {
  static std::map<std::size_t, Layout> cache;
  if (auto it = cache.find(n); it != cache.end()) return it->second;
  const Layout& L = packed(n);
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), std::mt19937(7));
  Layout S;
  S.box = L.box;
  for (const std::size_t i : order) {
    S.x.push_back(L.x[i]);
    S.q.push_back(L.q[i]);
    S.v.push_back(L.v[i]);
  }
  return cache.emplace(n, std::move(S)).first->second;
}
void BM_StepPackedShuffled(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto order =
      state.range(1) ? grains::BodyOrder::space_filling : grains::BodyOrder::as_added;
  auto sim = make<Plain>(shuffled(n), strong_g, true, warm_steps(n, 200), order);
  run_steps(state, *sim);
}
void BM_StepPackedLongRange(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  auto sim = make<Cohesive>(
      packed(n), strong_g, true, warm_steps(n, 200), grains::BodyOrder::space_filling,
      grains::CoarseLennardJones{.epsilon = lj_epsilon_zeta10(), .effective_radius = r_eff});
  run_steps(state, *sim);
}
/// Layout L with the paper's own damping, gamma_n = 5e-4 s integrated implicitly
/// (HertzMindlin::stiff_damping; docs/contacts.md "Stiff damping"), Eq. 5 clamped at F_n = 0 or
/// as printed (`clamp` false: the damping may pull, the solve has no bounds), after 200 steps of
/// it with the default solver, then timed with `solver`. Counters: the solve's mean iterations per
/// timed step (solver_iterations), and for the multilevel method the hierarchies built in the
/// timed steps (multilevel_builds) and their levels.
void stiff_steps(benchmark::State& state, const Layout& L, bool clamp,
                 const grains::StiffDampingSolver& solver) {
  grains::HertzMindlin stiff = law;
  stiff.restitution.reset();
  stiff.gamma_n = 5e-4;
  stiff.stiff_damping = true;
  stiff.clamp_normal_force = clamp;
  auto sim = make_with<Stiff>(
      stiff, [](std::size_t, const Eigen::Vector3d&) { return 0u; }, L, strong_g, true,
      warm_steps(L.x.size(), 200), grains::BodyOrder::space_filling, true);
  sim->set_stiff_damping_solver(solver);
  const grains::StiffDampingReport before = sim->stiff_damping_report();
  run_steps(state, *sim);
  const grains::StiffDampingReport& after = sim->stiff_damping_report();
  state.counters["solver_iterations"] = static_cast<double>(after.iterations - before.iterations) /
                                        static_cast<double>(after.solves - before.solves);
  if (solver.method == grains::StiffDampingSolver::Method::multilevel_conjugate_gradient) {
    state.counters["multilevel_builds"] =
        static_cast<double>(after.multilevel_builds - before.multilevel_builds);
    state.counters["multilevel_levels"] = static_cast<double>(after.multilevel_levels);
  }
}
/// The packed bed of state.range(0) triplets with the stiff damping (stiff_steps): second argument
/// the solver (0 accelerated gradient, 1 Gauss-Seidel, 2 conjugate gradients, 3 multilevel
/// conjugate gradients with the coarse operators refreshed each step, 4 the same with them kept
/// from the hierarchy's build, 5 conjugate gradients preconditioned by symmetric Gauss-Seidel;
/// 2-5 as printed only), third its tolerance as a power of ten, fourth Gauss-Seidel's
/// over-relaxation x 10 (after its default 8 plain sweeps).
void packed_stiff(benchmark::State& state, bool clamp) {
  grains::StiffDampingSolver solver;
  using Method = grains::StiffDampingSolver::Method;
  solver.method = state.range(1) == 5   ? Method::gauss_seidel_conjugate_gradient
                  : state.range(1) >= 3 ? Method::multilevel_conjugate_gradient
                  : state.range(1) == 2 ? Method::conjugate_gradient
                  : state.range(1)      ? Method::gauss_seidel
                                        : Method::accelerated_gradient;
  solver.multilevel_keep_coarse = state.range(1) == 4;
  solver.tolerance = std::pow(10.0, static_cast<double>(state.range(2)));
  solver.relaxation = 0.1 * static_cast<double>(state.range(3));
  stiff_steps(state, packed(static_cast<std::size_t>(state.range(0))), clamp, solver);
}
void BM_StepPackedStiff(benchmark::State& state) { packed_stiff(state, true); }
/// The same with Eq. 5 as printed (HertzMindlin::clamp_normal_force = false), arguments as above.
void BM_StepPackedStiffPrinted(benchmark::State& state) { packed_stiff(state, false); }
/// Eq. 5 as printed with the default solver and tolerance (grains::StiffDampingSolver{}: as
/// printed, conjugate gradients preconditioned by symmetric Gauss-Seidel): the packed bed of
/// state.range(0) triplets, to compare with BM_StepPacked.
void BM_StepStiffPrinted(benchmark::State& state) {
  stiff_steps(state, packed(static_cast<std::size_t>(state.range(0))), false, {});
}
/// The same in the settled 4 x 4-cell column state.range(0) paper cells deep (deep_column): how
/// the solve's iterations grow with the bed's depth.
void BM_StepStiffPrintedDeep(benchmark::State& state) {
  stiff_steps(state, deep_column(static_cast<std::size_t>(state.range(0))), false, {});
}
/// The packed bed of two materials (grains::Materials; the second has e = 0.7 and mu = 0.2, the
/// same stiffness, so the same step): second argument 0 gives the triplets their materials at
/// random (each contact one of three pairs), 1 by halves of the box (long runs of one pair).
using Mixture = grains::Simulation<PaperTriplet, grains::Materials<grains::HertzMindlin>,
                                   grains::LinkedCells, grains::BoxWalls, grains::Gravity>;
void BM_StepPackedMixture(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  grains::HertzMindlin b = law;
  b.restitution = 0.7;
  b.friction = 0.2;
  const Layout& L = packed(n);
  std::mt19937 rng(5);
  std::vector<std::uint32_t> random(n);
  for (auto& m : random) m = static_cast<std::uint32_t>(rng() % 2);
  const double half = 0.5 * L.box.x();
  auto sim = make_with<Mixture>(
      grains::Materials<grains::HertzMindlin>({law, b}),
      [&](std::size_t i, const Eigen::Vector3d& x) {
        return state.range(1) == 0 ? random[i] : std::uint32_t(x.x() > half);
      },
      L, strong_g, true, warm_steps(n, 200), grains::BodyOrder::space_filling, true);
  run_steps(state, *sim);
}
void BM_NeighborRebuild(benchmark::State& state) {
  auto sim = make<Plain>(packed(static_cast<std::size_t>(state.range(0))), strong_g, true, 0,
                         grains::BodyOrder::space_filling);
  grains::LinkedCells cells;
  for (auto _ : state) {
    cells.rebuild(sim->spheres(), 0.0);
    benchmark::DoNotOptimize(cells.pairs().data());
  }
  state.counters["per_triplet"] = benchmark::Counter(
      static_cast<double>(sim->body_count()),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["pairs_per_triplet"] =
      static_cast<double>(cells.pairs().size()) / static_cast<double>(sim->body_count());
}

}  // namespace

BENCHMARK(BM_StepDilute)
    ->Arg(3000)
    ->Arg(30000)
    ->Arg(300000)
    ->Arg(1000000)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK(BM_StepPacked)
    ->Arg(3000)
    ->Arg(30000)
    ->Arg(300000)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK(BM_StepPackedUntracked)->Arg(3000)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_StepPackedRolling)
    ->Arg(3000)
    ->Arg(30000)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK(BM_StepPackedRollingTwisting)
    ->Arg(3000)
    ->Arg(30000)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK(BM_StepDiluteAsAdded)
    ->Arg(30000)
    ->Arg(1000000)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK(BM_StepPackedShuffled)
    ->ArgsProduct({{3000, 30000, 300000}, {0, 1}})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK(BM_StepPackedLongRange)
    ->Arg(3000)
    ->Arg(30000)
    ->Arg(300000)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK(BM_StepPackedStiff)
    ->ArgsProduct({{3000}, {0}, {-4, -6, -8}, {10}})
    ->ArgsProduct({{3000}, {1}, {-4, -6, -8}, {10, 17}})
    ->ArgsProduct({{3000}, {1}, {-8}, {13, 15, 18}})
    ->Iterations(60)  // the same 60 steps for every solver, so the counters compare
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK(BM_StepPackedStiffPrinted)
    ->ArgsProduct({{3000}, {0, 1, 2, 3, 4, 5}, {-8}, {10}})
    ->ArgsProduct({{30000}, {2, 4}, {-8}, {10}})  // 10 copies side by side: wider, not deeper
    ->ArgsProduct({{3000}, {1}, {-8}, {17}})
    ->Iterations(60)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
// 60 steps, as the solvers' benchmarks above: the iterations per step fall as a bed settles on,
// so their mean compares only over the same steps.
BENCHMARK(BM_StepStiffPrinted)
    ->Arg(3000)
    ->Iterations(60)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK(BM_StepStiffPrintedDeep)
    ->Arg(30)
    ->Arg(120)
    ->Iterations(60)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK(BM_StepPackedMixture)
    ->ArgsProduct({{3000, 30000}, {0, 1}})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK(BM_NeighborRebuild)->Arg(3000)->Arg(30000)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
