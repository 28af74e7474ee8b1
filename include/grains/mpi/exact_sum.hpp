#pragma once
// grains::mpi::all_sum: the ExactSum of every rank's terms, on every rank: each rank's expansion
// (a few doubles) is gathered to all and merged, so the value is the exact sum of all the terms
// rounded once, the same bits for any number of ranks and any split of the terms among them
// (an MPI_Allreduce of doubles sums in an order the library chooses, which may differ with the
// rank count and even between calls). Needs MPI (link grains::mpi); collective over `comm`.
#include <mpi.h>

#include <cstddef>
#include <grains/core/exact_sum.hpp>
#include <grains/mpi/check.hpp>
#include <span>
#include <utility>
#include <vector>

namespace grains::mpi {

/// Several sums at once: element k of the result is the sum of every rank's local[k] (every rank
/// passes as many), in one exchange. Collective.
inline std::vector<ExactSum> all_sum(std::span<const ExactSum> local,
                                     MPI_Comm comm = MPI_COMM_WORLD) {
  constexpr const char* where = "grains::mpi::all_sum";
  int ranks = 0;
  detail::check(MPI_Comm_size(comm, &ranks), where, "MPI_Comm_size");
  // Each rank sends, for each sum, its non-finite part, its partials' count, then its partials.
  std::vector<double> mine;
  for (const ExactSum& s : local) {
    mine.push_back(s.non_finite());
    mine.push_back(static_cast<double>(s.partials().size()));
    mine.insert(mine.end(), s.partials().begin(), s.partials().end());
  }
  const int count = static_cast<int>(mine.size());
  std::vector<int> counts(static_cast<std::size_t>(ranks));
  detail::check(MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, comm), where,
                "MPI_Allgather of the expansion lengths");
  std::vector<int> offsets(counts.size() + 1, 0);
  for (std::size_t r = 0; r < counts.size(); ++r) offsets[r + 1] = offsets[r] + counts[r];
  std::vector<double> all(static_cast<std::size_t>(offsets.back()));
  detail::check(MPI_Allgatherv(mine.data(), count, MPI_DOUBLE, all.data(), counts.data(),
                               offsets.data(), MPI_DOUBLE, comm),
                where, "MPI_Allgatherv of the expansions");
  std::vector<ExactSum> total(local.size());
  for (std::size_t r = 0; r < counts.size(); ++r) {
    const double* at = all.data() + offsets[r];
    for (ExactSum& t : total) {
      const auto n = static_cast<std::size_t>(at[1]);
      t.merge(ExactSum::from_parts(std::span<const double>(at + 2, n), at[0]));
      at += 2 + n;
    }
  }
  return total;
}

/// The sum of every rank's `local` terms (collective: every rank of `comm` calls it), returned
/// on every rank. Merged in rank order; the value does not depend on that order (ExactSum).
inline ExactSum all_sum(const ExactSum& local, MPI_Comm comm = MPI_COMM_WORLD) {
  return std::move(all_sum(std::span<const ExactSum>(&local, 1), comm)[0]);
}

}  // namespace grains::mpi
