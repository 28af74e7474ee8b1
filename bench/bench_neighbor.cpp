// Neighbour-search costs for the triplet scene (docs/scene.md): a = 0.1 µm,
// b = 0.2 µm, d = 0.225 µm, bond angle 2π/3, R_eff = 3.15e-7 m.
//  - dilute: the paper's start, one triplet per 0.8 µm cell, random orientations (φ ≈ 0.09);
//  - packed: triplets on a cubic lattice of 0.40 µm with random orientations: the number density
//    of a bed slightly denser than the paper's φ = 0.55 (V / h^3 = 0.62 counting overlaps), with
//    about 3.7 overlapping sphere pairs per triplet (a settled bed has about 5); its pair counts,
//    not its structure, are what the neighbour search sees.
// Run: build/bench/bench_neighbor --benchmark_counters_tabular=true
// Counters: time/triplet (per call, per triplet; the suffix n means ns), pairs/triplet,
// contacts/triplet.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <grains/longrange/coarse_lennard_jones.hpp>
#include <grains/neighbor/brute_force.hpp>
#include <grains/neighbor/linked_cells.hpp>
#include <random>
#include <vector>

using namespace grains;

namespace {

constexpr double a = 0.1e-6, b = 0.2e-6, d = 0.225e-6, r_eff = 3.15e-7;

struct Scene {
  SphereArrays spheres;
  BodyArrays bodies;
};

/// n triplets on a k × k × 3k cubic lattice of spacing h (filled in order), random orientations.
Scene make_scene(std::size_t n, double h, std::uint64_t seed) {
  const Eigen::Vector3d body[3] = {{0.0, 0.0, 0.0},
                                   {0.5 * d, 0.5 * std::sqrt(3.0) * d, 0.0},
                                   {0.5 * d, -0.5 * std::sqrt(3.0) * d, 0.0}};
  const double radius[3] = {b, a, a};
  // Volume-weighted centre of the three spheres: close enough to the union's for neighbour search.
  const Eigen::Vector3d com =
      (b * b * b * body[0] + a * a * a * (body[1] + body[2])) / (b * b * b + 2 * a * a * a);
  const auto k = static_cast<std::size_t>(std::ceil(std::cbrt(n / 3.0)));
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Scene s;
  s.bodies.resize(n);
  s.spheres.resize(3 * n);
  for (std::size_t t = 0; t < n; ++t) {
    const Eigen::Vector3d c((t % k + 0.5) * h, ((t / k) % k + 0.5) * h, (t / (k * k) + 0.5) * h);
    const Eigen::Quaterniond q = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized();
    s.bodies.set_position(t, c);
    for (int m = 0; m < 3; ++m) {
      const std::size_t i = 3 * t + m;
      const Eigen::Vector3d x = c + q * (body[m] - com);
      s.spheres.x[i] = x.x();
      s.spheres.y[i] = x.y();
      s.spheres.z[i] = x.z();
      s.spheres.radius[i] = radius[m];
      s.spheres.owner[i] = static_cast<std::uint32_t>(t);
    }
  }
  return s;
}

constexpr double dilute_spacing = 0.8e-6, packed_spacing = 0.40e-6;

double spacing(int packed) { return packed ? packed_spacing : dilute_spacing; }

std::size_t count_contacts(const SphereArrays& s, std::span<const SpherePair> pairs) {
  std::size_t c = 0;
  for (const auto& p : pairs) {
    const double dx = s.x[p.i] - s.x[p.j], dy = s.y[p.i] - s.y[p.j], dz = s.z[p.i] - s.z[p.j];
    const double r = s.radius[p.i] + s.radius[p.j];
    c += dx * dx + dy * dy + dz * dz < r * r;
  }
  return c;
}

void set_counters(benchmark::State& state, std::size_t n, std::size_t pairs, std::size_t contacts) {
  state.counters["time/triplet"] =
      benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate |
                                                     benchmark::Counter::kInvert);
  state.counters["pairs/triplet"] = static_cast<double>(pairs) / n;
  state.counters["contacts/triplet"] = static_cast<double>(contacts) / n;
}

/// Args: triplets, packed (0/1), strategy (0 direct, 1 through_bodies), skin fraction × 100,
/// cell subdivision.
void BM_Rebuild(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const Scene s = make_scene(n, spacing(state.range(1)), 1);
  LinkedCells nl{VerletSkin{.skin_fraction = state.range(3) / 100.0},
                 state.range(2) ? SphereSearch::through_bodies : SphereSearch::direct,
                 static_cast<int>(state.range(4))};
  nl.rebuild(s.spheres, 0.0);  // warm buffers: the steady state allocates nothing
  for (auto _ : state) {
    nl.rebuild(s.spheres, 0.0);
    benchmark::DoNotOptimize(nl.pairs().data());
  }
  set_counters(state, n, nl.pairs().size(), count_contacts(s.spheres, nl.pairs()));
}

void BM_BruteForceRebuild(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const Scene s = make_scene(n, spacing(state.range(1)), 1);
  BruteForceNeighbors nl;
  for (auto _ : state) {
    nl.rebuild(s.spheres, 0.0);
    benchmark::DoNotOptimize(nl.pairs().data());
  }
  set_counters(state, n, nl.pairs().size(), count_contacts(s.spheres, nl.pairs()));
}

/// The body list for Eq. 9's cut-off 3 R_eff.
void BM_RebuildBodies(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const Scene s = make_scene(n, spacing(state.range(1)), 1);
  const CoarseLennardJones lj{.epsilon = 1e-20, .effective_radius = r_eff};
  LinkedCells nl;
  nl.rebuild_bodies(s.bodies, lj.cutoff());
  for (auto _ : state) {
    nl.rebuild_bodies(s.bodies, lj.cutoff());
    benchmark::DoNotOptimize(nl.body_pairs().data());
  }
  set_counters(state, n, nl.body_pairs().size(), 0);
}

/// The per-step displacement test (half-skin criterion) over all spheres.
void BM_NeedsRebuild(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  Scene s = make_scene(n, spacing(state.range(1)), 1);
  LinkedCells nl;
  nl.rebuild(s.spheres, 0.0);
  for (double& x : s.spheres.x) x += 1e-12;  // moved, but far less than half the skin
  for (auto _ : state) benchmark::DoNotOptimize(nl.needs_rebuild(s.spheres));
  set_counters(state, n, nl.pairs().size(), 0);
}

/// The per-step pass over the sphere list: distance and overlap test of every listed pair (what
/// the step does before calling the contact law), counting contacts.
void BM_PairDistanceCheck(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const Scene s = make_scene(n, spacing(state.range(1)), 1);
  LinkedCells nl{VerletSkin{.skin_fraction = state.range(2) / 100.0}};
  nl.rebuild(s.spheres, 0.0);
  std::size_t contacts = 0;
  for (auto _ : state) {
    contacts = count_contacts(s.spheres, nl.pairs());
    benchmark::DoNotOptimize(contacts);
  }
  set_counters(state, n, nl.pairs().size(), contacts);
  if (!nl.pairs().empty())
    state.counters["time/pair"] = benchmark::Counter(
        static_cast<double>(nl.pairs().size()),
        benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

}  // namespace

BENCHMARK(BM_Rebuild)
    ->ArgNames({"triplets", "packed", "through_bodies", "skin%", "subdiv"})
    ->ArgsProduct({{3000, 30000}, {0, 1}, {0, 1}, {25}, {1, 2}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Rebuild)
    ->ArgNames({"triplets", "packed", "through_bodies", "skin%", "subdiv"})
    ->ArgsProduct({{3000}, {1}, {0, 1}, {10, 50}, {1, 2}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BruteForceRebuild)
    ->ArgNames({"triplets", "packed"})
    ->Args({3000, 1})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RebuildBodies)
    ->ArgNames({"triplets", "packed"})
    ->ArgsProduct({{3000, 30000}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_NeedsRebuild)->ArgNames({"triplets", "packed"})->ArgsProduct({{3000, 30000}, {1}});
BENCHMARK(BM_PairDistanceCheck)
    ->ArgNames({"triplets", "packed", "skin%"})
    ->ArgsProduct({{3000, 30000}, {0, 1}, {10, 25, 50}});

BENCHMARK_MAIN();
