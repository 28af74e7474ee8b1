#pragma once
// What the MPI test programs share: MPI started and ended around main's checks, this process's
// rank and the rank count, the failed checks summed over ranks, and bit equality of doubles.
#include <mpi.h>

#include <cstring>

namespace grains_mpi_test {

/// MPI_COMM_WORLD for one program: MPI_Init on construction (with `funneled`,
/// MPI_Init_thread at MPI_THREAD_FUNNELED, for threads per rank; `provided`: the level MPI
/// gives), MPI_Finalize on destruction.
struct World {
  int rank = 0, ranks = 1, provided = MPI_THREAD_SINGLE;
  World(int& argc, char**& argv, bool funneled = false) {
    if (funneled)
      MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
    else
      MPI_Init(&argc, &argv);
    MPI_Query_thread(&provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  }
  World(const World&) = delete;
  World& operator=(const World&) = delete;
  ~World() { MPI_Finalize(); }
  /// Every rank's failed checks summed (collective).
  int all_failures(int failures) const {
    int all = 0;
    MPI_Allreduce(&failures, &all, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
    return all;
  }
};

inline bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace grains_mpi_test
