// bench_mpi: one scene of the paper's triplets stepped by grains::mpi::DistributedSimulation over
// the ranks it is started on, and what each rank holds, sends and costs per step.
//
//   mpirun -np R build/release/bench/bench_mpi [NX NY NZ [STEPS [EPSILON_ZJ [THREADS [WARMUP]]]]]
//   mpirun -np R build/release/bench/bench_mpi bed FILE COPIES [STEPS [THREADS]]
//
// The fall: NX x NY x NZ triplets (default 12 x 12 x 12) on a cubic lattice of 0.8 um cells with
// random orientations and velocities up to 1 m/s, in a box of six walls under a strong gravity
// (5e6 m/s^2, so that the bed forms in a few microseconds), Hertz-Mindlin (E = 1e8 Pa, nu = 0.3,
// mu = 0.3, e = 0.5, impacts past its small-strain limit accepted) and, where EPSILON_ZJ > 0,
// Eq. 9's cohesion (R_eff = 0.315 um). It runs STEPS steps (default 2000) after WARMUP unmeasured
// ones (default 20 000: the fall into a bed; 0 times the lattice's fall itself).
// The bed: bench_step's packed bed (BM_StepPacked/N), the settled 3000 triplets that bench_step
// keeps in FILE (GRAINS_BENCH_BED=FILE), COPIES of them side by side (100: BM_StepPacked/300000),
// under its law, gravity (2e5 m/s^2) and step, 200 unmeasured steps, then STEPS (default 200).
// It prints, per rank: owned bodies, ghosts, listed sphere pairs, touching contacts, long-range
// pairs, neighbours, ghost messages and bytes sent per step, the CPU time per step of the step's
// own work (the rank's compute) and of everything (the messages, the waits in them, which Open MPI
// spends polling, and the rebuilds included), the wall time per step, and the compute per owned
// triplet-step; then the imbalance (the largest rank's compute over the mean) and the wall time
// per triplet-step. THREADS (default 1): each rank's passes on that many threads (set_threads; MPI
// is started at MPI_THREAD_FUNNELED; the CPU times are then the process's, all its threads').
// Every rank's bits are the serial run's (docs/mpi.md), so the numbers measure only the
// decomposition's cost.
#include <mpi.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <grains/grains.hpp>
#include <grains/mpi/distributed_simulation.hpp>
#include <random>
#include <string>
#include <vector>

#include "../../tests/step/particles.hpp"
#include "../packed_bed.hpp"

namespace {

/// This thread's CPU time [s], or with `process` every thread's of the process.
double cpu_seconds(bool process) {
  timespec t{};
  clock_gettime(process ? CLOCK_PROCESS_CPUTIME_ID : CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

template <class Sim>
void add_scene(Sim& sim, int nx, int ny, int nz) {
  using namespace grains;
  const Clump<3> triplet(shapes::paper_triplet::spheres(), shapes::paper_triplet::density);
  const double cell = 0.8e-6;  // [m]
  std::mt19937_64 rng(2026);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        sim.add_particle(triplet, cell * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5),
                         Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng) + 1.5).normalized(),
                         Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.58);
  sim.set_expected_impact_speed(12.0);
  sim.set_time_step(0.5 * sim.time_step_limit().max_dt);
}

/// Times `steps` steps of sim (its scene added by add(sim), named `scene`) after `warmup`, and
/// prints rank 0's table.
template <class Sim, class Add>
int run(Sim& sim, const char* scene, Add&& add, int steps, int threads, int warmup, int rank,
        int ranks) {
  sim.set_threads(threads);
  add(sim);
  sim.initialize();
  sim.run(static_cast<std::size_t>(warmup));
  MPI_Barrier(MPI_COMM_WORLD);
  const bool process = threads > 1;
  const double w0 = MPI_Wtime(), c0 = cpu_seconds(process);
  const double k0 = sim.rank_report().compute_seconds;
  sim.run(static_cast<std::size_t>(steps));
  const double cpu = cpu_seconds(process) - c0;
  MPI_Barrier(MPI_COMM_WORLD);
  const double wall = MPI_Wtime() - w0;
  const grains::mpi::RankReport r = sim.rank_report();
  const double row[] = {double(r.owned),
                        double(r.ghosts),
                        double(r.listed_pairs),
                        double(r.touching),
                        double(r.long_range_pairs),
                        double(r.neighbours),
                        double(r.messages_per_step),
                        double(r.bytes_per_step),
                        (r.compute_seconds - k0) / steps,
                        cpu / steps,
                        wall / steps};
  constexpr int w = sizeof(row) / sizeof(row[0]);
  std::vector<double> all(static_cast<std::size_t>(w * ranks));
  MPI_Gather(row, w, MPI_DOUBLE, all.data(), w, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  if (rank != 0) return 0;
  std::printf(
      "%s (%zu triplets), %d steps of %.3g s on %d rank(s) x %d thread(s); %zu "
      "rebuilds, the cuts moved at %zu\n",
      scene, sim.body_count(), steps, sim.time_step(), ranks, threads, sim.rebuild_count(),
      sim.recut_count());
  std::printf(
      "| rank | owned | ghosts | listed pairs | touching | long-range pairs | neighbours | "
      "messages/step | bytes/step | compute CPU us/step | all CPU us/step | wall us/step | "
      "compute ns per owned triplet-step |\n|");
  for (int c = 0; c < 13; ++c) std::printf(" --- |");
  std::printf("\n");
  double most = 0.0, sum = 0.0;
  for (int q = 0; q < ranks; ++q) {
    const double* v = all.data() + q * w;
    std::printf(
        "| %d | %.0f | %.0f | %.0f | %.0f | %.0f | %.0f | %.0f | %.0f | %.1f | %.1f | %.1f | %.1f "
        "|\n",
        q, v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8] * 1e6, v[9] * 1e6, v[10] * 1e6,
        v[0] > 0 ? v[8] / v[0] * 1e9 : 0.0);
    most = std::max(most, v[8]);
    sum += v[8];
  }
  std::printf("imbalance (largest compute CPU time over the mean): %.3f\n", most / (sum / ranks));
  std::printf("wall ns per triplet-step: %.1f\n",
              all[10] / static_cast<double>(sim.body_count()) * 1e9);
  return 0;
}

/// Rank 0 prints `message` to stderr; the exit status of a usage error.
int refuse(int rank, const std::string& message) {
  if (rank == 0) std::fprintf(stderr, "%s\n", message.c_str());
  return 2;
}

/// The fall (NX NY NZ [STEPS [EPSILON_ZJ [THREADS [WARMUP]]]]).
int fall(int argc, char** argv, int rank, int ranks) {
  int nx = 12, ny = 12, nz = 12, steps = 2000, threads = 1, warmup = 20000;
  double epsilon_zj = 0.0;
  if (argc != 1 && (argc < 4 || argc > 8))
    return refuse(rank,
                  "usage: bench_mpi [NX NY NZ [STEPS [EPSILON_ZJ [THREADS [WARMUP]]]]] or "
                  "bench_mpi bed FILE COPIES [STEPS [THREADS]] (got " +
                      std::to_string(argc - 1) + " arguments)");
  if (argc >= 4) nx = std::atoi(argv[1]), ny = std::atoi(argv[2]), nz = std::atoi(argv[3]);
  if (argc >= 5) steps = std::atoi(argv[4]);
  if (argc >= 6) epsilon_zj = std::atof(argv[5]);
  if (argc >= 7) threads = std::atoi(argv[6]);
  if (argc >= 8) warmup = std::atoi(argv[7]);
  if (nx < 1 || ny < 1 || nz < 1 || steps < 1 || threads < 1 || warmup < 0 || !(epsilon_zj >= 0.0))
    return refuse(rank,
                  "bench_mpi: NX, NY, NZ, STEPS and THREADS must be whole numbers >= 1, WARMUP one "
                  ">= 0 and EPSILON_ZJ a number >= 0 [zJ]");
  using namespace grains;
  const double cell = 0.8e-6;  // [m], as add_scene
  // The impacts of this fall are past Hertz's small-strain limit: accepted for a benchmark of the
  // numerics, as in the tests' piles.
  const HertzMindlin law{.young_modulus = 1e8,
                         .poisson_ratio = 0.3,
                         .friction = 0.3,
                         .restitution = 0.5,
                         .max_overlap_ratio = 10.0};
  const BoxWalls walls{.lower = {0, 0, 0}, .upper = cell * Eigen::Vector3d(nx, ny, nz + 1)};
  const Gravity gravity{{0.0, 0.0, -5e6}};
  const std::string scene =
      std::to_string(nx) + " x " + std::to_string(ny) + " x " + std::to_string(nz) + " fall";
  auto add = [&](auto& sim) { add_scene(sim, nx, ny, nz); };
  if (epsilon_zj > 0.0) {
    mpi::DistributedSimulation<Clump<3>, HertzMindlin, LinkedCells, BoxWalls, Gravity,
                               CoarseLennardJones>
        sim(MPI_COMM_WORLD, law, LinkedCells{}, walls, gravity,
            CoarseLennardJones{.epsilon = epsilon_zj * 1e-21, .effective_radius = 0.315e-6});
    return run(sim, scene.c_str(), add, steps, threads, warmup, rank, ranks);
  }
  mpi::DistributedSimulation<Clump<3>, HertzMindlin, LinkedCells, BoxWalls, Gravity> sim(
      MPI_COMM_WORLD, law, LinkedCells{}, walls, gravity);
  return run(sim, scene.c_str(), add, steps, threads, warmup, rank, ranks);
}

/// bench_step's packed bed (bed FILE COPIES [STEPS [THREADS]]): its scene as bench_step's
/// make_with builds it for BM_StepPacked.
int bed(int argc, char** argv, int rank, int ranks) {
  if (argc < 4 || argc > 6)
    return refuse(rank, "usage: bench_mpi bed FILE COPIES [STEPS [THREADS]] (got " +
                            std::to_string(argc - 2) + " arguments after bed)");
  const std::string file = argv[2];
  const int copies = std::atoi(argv[3]), steps = argc >= 5 ? std::atoi(argv[4]) : 200,
            threads = argc >= 6 ? std::atoi(argv[5]) : 1;
  if (copies < 1 || steps < 1 || threads < 1)
    return refuse(rank, "bench_mpi bed: COPIES, STEPS and THREADS must be whole numbers >= 1");
  grains::bench::Layout tile;
  if (!grains::bench::load_layout(file, grains::bench::bed_triplets, tile))
    return refuse(rank, "bench_mpi bed: " + file +
                            " does not hold bench_step's settled bed of 3000 triplets; write it "
                            "with GRAINS_BENCH_BED=" +
                            file + " bench_step --benchmark_filter='^BM_StepPacked/3000/'");
  const grains::bench::Layout L =
      grains::bench::side_by_side(tile, static_cast<std::size_t>(copies));
  using namespace grains;
  mpi::DistributedSimulation<test::PaperTriplet, HertzMindlin, LinkedCells, BoxWalls, Gravity> sim(
      MPI_COMM_WORLD, bench::bed_law, LinkedCells{}, BoxWalls{.lower = {0, 0, 0}, .upper = L.box},
      Gravity{{0, 0, -bench::bed_gravity}});
  auto add = [&](auto& s) {
    for (std::size_t i = 0; i < L.x.size(); ++i)
      s.add_particle(test::PaperTriplet{}, L.x[i], L.q[i], L.v[i]);
    s.accept_initial_overlaps(true);
    s.set_expected_impact_speed(bench::bed_impact_speed);
    s.set_time_step(s.time_step_limit().max_dt);
  };
  const std::string scene = "bench_step's packed bed x " + std::to_string(copies);
  return run(sim, scene.c_str(), add, steps, threads, 200, rank, ranks);
}

}  // namespace

int main(int argc, char** argv) {
  int provided = MPI_THREAD_SINGLE;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  int rc = 0;
  try {
    rc = argc >= 2 && std::string(argv[1]) == "bed" ? bed(argc, argv, rank, ranks)
                                                    : fall(argc, argv, rank, ranks);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_mpi: rank %d: %s\n", rank, e.what());
    rc = 1;
  }
  MPI_Finalize();
  return rc;
}
