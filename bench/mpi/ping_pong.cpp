// ping_pong: the time of one message between two ranks, by size: the latency and bandwidth the
// scaling model of docs/mpi.md takes ("Scaling").
//
//   mpirun -np 2 build/release/bench/ping_pong [ROUNDS]
//
// Ranks 0 and 1 send a message of each size (8 B to 4 MiB, by factors of 4) back and forth
// ROUNDS times (default 2000, fewer for the large sizes so that each size takes about the same
// volume); the time of one way is half the round trip, the median over five repetitions of the
// rounds. Prints one line per size: bytes, microseconds one way, GB/s. Ranks past 1 wait.
#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <vector>

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  if (ranks < 2) {
    if (rank == 0) std::fprintf(stderr, "ping_pong: start it on two ranks (mpirun -np 2)\n");
    MPI_Finalize();
    return 2;
  }
  const long rounds = argc > 1 ? std::atol(argv[1]) : 2000;
  if (rounds < 1) {
    if (rank == 0) std::fprintf(stderr, "ping_pong: ROUNDS must be a positive count\n");
    MPI_Finalize();
    return 2;
  }
  if (rank == 0) std::printf("%12s %14s %10s\n", "bytes", "us_one_way", "GB_per_s");
  std::vector<char> buffer(std::size_t{4} << 20);
  for (std::size_t bytes = 8; bytes <= buffer.size(); bytes *= 4) {
    const long n = std::max(10L, std::min(rounds, static_cast<long>(rounds * 4096 / bytes)));
    std::vector<double> one_way;
    for (int rep = 0; rep < 5; ++rep) {
      MPI_Barrier(MPI_COMM_WORLD);
      const double t0 = MPI_Wtime();
      for (long i = 0; i < n && rank < 2; ++i) {
        const int count = static_cast<int>(bytes);
        if (rank == 0) {
          MPI_Send(buffer.data(), count, MPI_CHAR, 1, 0, MPI_COMM_WORLD);
          MPI_Recv(buffer.data(), count, MPI_CHAR, 1, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        } else {
          MPI_Recv(buffer.data(), count, MPI_CHAR, 0, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
          MPI_Send(buffer.data(), count, MPI_CHAR, 0, 0, MPI_COMM_WORLD);
        }
      }
      one_way.push_back((MPI_Wtime() - t0) / (2.0 * static_cast<double>(n)));
    }
    std::nth_element(one_way.begin(), one_way.begin() + 2, one_way.end());
    const double t = one_way[2];
    if (rank == 0)
      std::printf("%12zu %14.3f %10.3f\n", bytes, 1e6 * t, static_cast<double>(bytes) / t * 1e-9);
  }
  MPI_Finalize();
  return 0;
}
