// Cost of the analysis functors on a triplet bed: N Σ2v triplets on a jittered cubic grid of
// 0.55 µm (about the density of the settled bed), random orientations. Counter "bodies" is a rate:
// bodies analysed per second; compare N = 3000 with N = 24000 for the O(N) scaling.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cmath>
#include <grains/analysis/bond_orientational.hpp>
#include <grains/analysis/coordination.hpp>
#include <grains/analysis/packing_fraction.hpp>
#include <grains/analysis/radial_distribution.hpp>
#include <random>

namespace {

struct Bed {
  grains::SphereArrays spheres;
  grains::BodyArrays bodies;
  grains::analysis::AxisBox container;
};

Bed make_bed(int nx, int nz) {
  const double a = 0.1e-6, b = 0.2e-6, d = 0.225e-6, h = 0.55e-6;
  Bed bed;
  const int n = nx * nx * nz;
  bed.bodies.resize(static_cast<std::size_t>(n));
  bed.spheres.resize(static_cast<std::size_t>(3 * n));
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> jitter(-0.05e-6, 0.05e-6);
  const Eigen::Vector3d off[3] = {
      {0, 0, 0}, {d * 0.5, d * std::sqrt(0.75), 0}, {d * 0.5, -d * std::sqrt(0.75), 0}};
  int body = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < nx; ++j)
      for (int i = 0; i < nx; ++i, ++body) {
        const Eigen::Vector3d c((i + 0.5) * h + jitter(rng), (j + 0.5) * h + jitter(rng),
                                (k + 0.5) * h + jitter(rng));
        const Eigen::Quaterniond q = Eigen::Quaterniond::UnitRandom();
        bed.bodies.set_position(static_cast<std::size_t>(body), c);
        for (int m = 0; m < 3; ++m) {
          const auto s = static_cast<std::size_t>(3 * body + m);
          const Eigen::Vector3d p = c + q * off[m];
          bed.spheres.x[s] = p.x();
          bed.spheres.y[s] = p.y();
          bed.spheres.z[s] = p.z();
          bed.spheres.radius[s] = m == 0 ? b : a;
          bed.spheres.owner[s] = static_cast<std::uint32_t>(body);
        }
      }
  bed.container = {Eigen::Vector3d::Zero(), Eigen::Vector3d(nx * h, nx * h, nz * h)};
  return bed;
}

Bed& bed_for(int n) {
  static Bed small = make_bed(10, 30), large = make_bed(20, 60);
  return n == 3000 ? small : large;
}

void set_rate(benchmark::State& state, int n) {
  state.counters["bodies"] =
      benchmark::Counter(static_cast<double>(n) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
}

void BM_packing_fraction(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Bed& bed = bed_for(n);
  for (auto _ : state)
    benchmark::DoNotOptimize(
        grains::analysis::packing_fraction(bed.spheres, bed.bodies, bed.container).phi);
  set_rate(state, n);
}

void BM_mean_coordination(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Bed& bed = bed_for(n);
  const auto region = bed.container.shrunk(0.3e-6);
  for (auto _ : state)
    benchmark::DoNotOptimize(
        grains::analysis::mean_coordination(bed.spheres, bed.bodies, region).mean);
  set_rate(state, n);
}

void BM_radial_distribution(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Bed& bed = bed_for(n);
  const auto region = bed.container.shrunk(1e-6);
  for (auto _ : state)
    benchmark::DoNotOptimize(grains::analysis::radial_distribution(bed.spheres, region).g.data());
  set_rate(state, n);
}

void BM_bond_order_and_g6(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Bed& bed = bed_for(n);
  const auto region = bed.container.shrunk(1e-6);
  for (auto _ : state) {
    const auto order =
        grains::analysis::bond_order(bed.spheres, {.l = 6, .neighbor_cutoff = 0.45e-6});
    benchmark::DoNotOptimize(grains::analysis::bond_correlation(bed.spheres.x, bed.spheres.y,
                                                                bed.spheres.z, order, region)
                                 .G.data());
  }
  set_rate(state, n);
}

}  // namespace

BENCHMARK(BM_packing_fraction)->Arg(3000)->Arg(24000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_mean_coordination)->Arg(3000)->Arg(24000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_radial_distribution)->Arg(3000)->Arg(24000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_bond_order_and_g6)->Arg(3000)->Arg(24000)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
