// ns per Hertz-Mindlin contact evaluation (the law alone, history included), on a batch of
// contacts with varied overlaps, normals and velocities; both damping modes; one contact per call
// (force) and SIMD lanes in blocks of 64 (force_lanes, what the simulation calls); and through
// grains::Materials with one material, two in runs, two at random.
#include <benchmark/benchmark.h>

#include <cmath>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/contact/materials.hpp>
#include <grains/passes/contact_working_set.hpp>
#include <memory>
#include <random>
#include <vector>

namespace {

/// The paper's material with either damping mode, prepared.
template <bool Eq5>
grains::HertzMindlin::Prepared kernel() {
  grains::HertzMindlin law{.young_modulus = 1e8, .poisson_ratio = 0.3, .friction = 0.3};
  if (Eq5)
    law.gamma_n = 1e-9;
  else
    law.restitution = 0.5;
  return law.prepared();
}

/// ns per contact, from the iterations of n contacts.
void per_contact(benchmark::State& state, std::size_t n) {
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
  // Seconds per contact (printed with an SI prefix: "5n" = 5 ns).
  state.counters["per_contact"] =
      benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate |
                                                     benchmark::Counter::kInvert);
}

template <bool Eq5>
void BM_HertzMindlinForce(benchmark::State& state) {
  const std::size_t n = 4096;
  const auto k = kernel<Eq5>();
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<grains::ContactPoint> pts(n);
  std::vector<grains::HertzMindlin::History> hist(n);
  for (auto& p : pts) {
    Eigen::Vector3d nrm(u(rng), u(rng), u(rng));
    p = grains::ContactPoint{nrm.normalized(), 1e-10 * (1.1 + u(rng)), 7e-8, 3e-17,
                             Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.01};
  }
  double sink = 0.0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < n; ++i) {
      const auto f = k.force(pts[i], hist[i], 1e-9);
      sink += f.force.x() + f.elastic_energy;
    }
    benchmark::DoNotOptimize(sink);
    benchmark::ClobberMemory();
  }
  per_contact(state, n);
}

/// The same contacts through the lane-wise kernel k, in blocks of 64 as the simulation calls it,
/// with the history moved into columns and back as the simulation does; pair: each contact's
/// material pair (grains::Materials), or empty.
template <class Kernel>
void lanes(benchmark::State& state, const Kernel& k, const std::vector<std::uint32_t>& pair) {
  const std::size_t n = 4096, block = 64;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> in[9], out[6];
  for (auto& a : in) a.resize(n);
  for (auto& a : out) a.resize(n);
  std::vector<grains::HertzMindlin::History> hist(n);
  auto blk =
      std::make_unique<grains::detail::ContactBlock<Kernel, grains::HertzMindlin::History>>();
  for (std::size_t i = 0; i < n; ++i) {  // the draws of BM_HertzMindlinForce, in its order
    const Eigen::Vector3d nrm = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    in[0][i] = nrm.x();
    in[1][i] = nrm.y();
    in[2][i] = nrm.z();
    in[3][i] = 1e-10 * (1.1 + u(rng));
    in[4][i] = 7e-8;
    in[5][i] = 3e-17;
    const Eigen::Vector3d v = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.01;
    in[6][i] = v.x();
    in[7][i] = v.y();
    in[8][i] = v.z();
  }
  double sink = 0.0;
  for (auto _ : state) {
    for (std::size_t b = 0; b < n; b += block) {
      const grains::ContactLanes lanes{block,
                                       &in[0][b],
                                       &in[1][b],
                                       &in[2][b],
                                       &in[3][b],
                                       &in[4][b],
                                       &in[5][b],
                                       &in[6][b],
                                       &in[7][b],
                                       &in[8][b],
                                       &out[0][b],
                                       &out[1][b],
                                       &out[2][b],
                                       &out[3][b],
                                       &out[4][b],
                                       &out[5][b],
                                       blk->columns,
                                       blk->stride,
                                       pair.empty() ? nullptr : &pair[b]};
      for (std::size_t i = 0; i < block; ++i)
        blk->set_history(i, hist[b + i]);  // as the simulation
      k.force_lanes(lanes, 1e-9);
      for (std::size_t i = 0; i < block; ++i) blk->get_history(i, hist[b + i]);
    }
    sink += out[0][n - 1] + out[3][0];
    benchmark::DoNotOptimize(sink);
    benchmark::ClobberMemory();
  }
  per_contact(state, n);
}

template <bool Eq5>
void BM_HertzMindlinLanes(benchmark::State& state) {
  lanes(state, kernel<Eq5>(), {});
}

/// grains::Materials over the same contacts (restitution damping): one material (every contact
/// pair 0), two materials with the pair changing every 16 contacts (bodies added material by
/// material), and two materials at random (each sphere's material drawn: three pairs).
void BM_MaterialsLanes(benchmark::State& state) {
  grains::HertzMindlin a{
      .young_modulus = 1e8, .poisson_ratio = 0.3, .friction = 0.3, .restitution = 0.5};
  grains::HertzMindlin b = a;
  b.young_modulus = 3e8;
  b.restitution = 0.7;
  const int mode = static_cast<int>(state.range(0));
  const grains::Materials<grains::HertzMindlin> law =
      mode == 0 ? grains::Materials<grains::HertzMindlin>({a})
                : grains::Materials<grains::HertzMindlin>({a, b});
  const auto k = law.prepared();
  std::vector<std::uint32_t> pair(4096, 0);
  std::mt19937 rng(2);
  for (std::size_t i = 0; i < pair.size(); ++i) {
    const auto a = static_cast<std::uint32_t>(mode == 1 ? (i / 16) % 2 : rng() % 2);
    const auto b = static_cast<std::uint32_t>(mode == 1 ? (i / 32) % 2 : rng() % 2);
    pair[i] = mode == 0 ? 0 : k.pair(a, b);
  }
  lanes(state, k, pair);
}

}  // namespace

BENCHMARK_TEMPLATE(BM_HertzMindlinForce, false)->Name("HertzMindlin/restitution");
BENCHMARK_TEMPLATE(BM_HertzMindlinForce, true)->Name("HertzMindlin/gamma_n");
BENCHMARK_TEMPLATE(BM_HertzMindlinLanes, false)->Name("HertzMindlinLanes/restitution");
BENCHMARK_TEMPLATE(BM_HertzMindlinLanes, true)->Name("HertzMindlinLanes/gamma_n");
BENCHMARK(BM_MaterialsLanes)->Name("MaterialsLanes/one")->Arg(0);
BENCHMARK(BM_MaterialsLanes)->Name("MaterialsLanes/runs_of_16")->Arg(1);
BENCHMARK(BM_MaterialsLanes)->Name("MaterialsLanes/random")->Arg(2);
BENCHMARK_MAIN();
