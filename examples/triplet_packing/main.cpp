// triplet_packing: random packing of Σ2v(2π/3) triplets settling under gravity (tool.hpp holds
// the tool; README.md). On one process the scene is a grains::Simulation. Where MPI was found,
// `mpirun -np R triplet_packing ...` with R > 1, or a --resume of a run that was checkpointed
// over ranks, runs it over the ranks instead (mpi_run.cpp, docs/mpi.md "The packing tool on
// ranks").
#include "tool.hpp"

#if defined(__GLIBC__)  // (defined by the C library's headers, which tool.hpp includes)
#include <malloc.h>
#endif

namespace {
/// The run loop allocates and frees buffers of tens of MB at every output (the gathered scene,
/// a snapshot's text, a checkpoint's state). glibc's default maps such a buffer afresh each time
/// and returns it at its free, so every output pays a page fault per 4 KiB of it; kept in the
/// heap (mapped only past 32 MiB, the heap's top returned past 1 GiB free) they are reused
/// (docs/outputs.md, "Memory between outputs"). No effect on any result.
void keep_large_buffers() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's largest (half its heap size, 64 MiB)
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}
/// The ranks the launcher started this program on (Open MPI's and MPICH's variables; 1 without
/// mpirun), known before MPI is initialised.
int launched_ranks() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
    if (const char* n = std::getenv(v)) return std::max(1, std::atoi(n));
  return 1;
}
}  // namespace

#ifdef GRAINS_TRIPLET_PACKING_MPI
int run_over_ranks(int argc, char** argv);  // mpi_run.cpp
#endif

static int run_main(int argc, char** argv) {
#ifdef GRAINS_TRIPLET_PACKING_MPI
  if (launched_ranks() > 1) return run_over_ranks(argc, argv);
#else
  if (launched_ranks() > 1) {
    // Every rank would run the whole scene into one folder (all but one refused as busy).
    if (std::getenv("OMPI_COMM_WORLD_RANK") == nullptr ||
        std::string(std::getenv("OMPI_COMM_WORLD_RANK")) == "0")
      std::fprintf(stderr,
                   "%s: error: started on %d MPI ranks, but this build has no MPI (it was not "
                   "found when the project was configured); run it without mpirun, or rebuild "
                   "with MPI (docs/building.md, \"MPI\")\n",
                   program, launched_ranks());
    return 2;
  }
#endif
  return tool_main(argc, argv, [&](const Options& o) {
    if (o.resume && resumes_from_checkpoint(o, 0) && written_over_ranks(checkpoint_path(o, 0))) {
#ifdef GRAINS_TRIPLET_PACKING_MPI
      return run_over_ranks(argc, argv);  // on one rank: the checkpoint is in that format
#else
      throw UsageError("--resume " + o.out.string() + ": " + checkpoint_path(o, 0).string() +
                       " was written by a run over MPI ranks (grains::mpi::DistributedSimulation), "
                       "and this build has no MPI; continue it with a build that has (mpirun -np "
                       "R triplet_packing --resume DIR, any R)");
#endif
    }
    if (o.wall_cohesion) return run_all<SimCohesiveWalls>(o);
    return o.epsilon > 0.0 ? run_all<SimCohesive>(o) : run_all<SimDry>(o);
  });
}

int main(int argc, char** argv) {
  keep_large_buffers();
  return grains::io::checked_exit(program, run_main(argc, argv));
}
