// triplet_packing over MPI ranks (docs/mpi.md, "The packing tool on ranks"): one realization
// stepped by grains::mpi::DistributedSimulation, with the bits of the run on one process in every
// output file; rank 0 writes every file and message. Compiled where MPI was found, beside
// main.cpp, and instantiating only the scenes the distributed step takes (the three of tool.hpp;
// the stiff damping and several realizations are refused by name). --threads T runs each rank's
// passes on T threads (MPI started at MPI_THREAD_FUNNELED: the messages stay on the main thread).
#include <mpi.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <grains/mpi/distributed_simulation.hpp>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "tool.hpp"

namespace {

template <class Serial>
struct DistributedOf;
template <class Particle, class... Policies>
struct DistributedOf<grains::Simulation<Particle, Policies...>> {
  using type = grains::mpi::DistributedSimulation<Particle, Policies...>;
};

/// The serial scene `Serial` stepped over the ranks of MPI_COMM_WORLD, with the members of
/// grains::Simulation that tool.hpp's run uses. Its views of the whole scene (bodies, spheres,
/// contact counts) are gathered to every rank once per step they are asked at; each call that
/// gathers, steps or saves is collective, and tool.hpp makes them on every rank in one order.
template <class Serial>
class OverRanks {
  using D = typename DistributedOf<Serial>::type;

 public:
  using serial_type = Serial;
  static constexpr bool has_long_range = Serial::has_long_range;

  /// The policies make_simulation() gives grains::Simulation, which leaves ImplicitDamping (the
  /// second of each scene's policies) to its default; the distributed step takes every policy.
  template <class... P>
  explicit OverRanks(const grains::HertzMindlin& law, P&&... rest)
      : d_(std::make_unique<D>(MPI_COMM_WORLD, law, grains::ImplicitDamping{},
                               std::forward<P>(rest)...)) {}

  void add_particle(const Triplet& shape, const Eigen::Vector3d& x, const Eigen::Quaterniond& q) {
    d_->add_particle(shape, x, q);
    // The radii, for the checks before initialize() (spheres()).
    for (const auto& s : shape.body_spheres()) {
      added_.resize(added_.size() + 1);
      added_.radius.back() = s.radius;
    }
  }
  /// Threads per rank (--threads T; mpi_run.cpp has checked MPI's thread level).
  void set_threads(int n) { d_->set_threads(n); }
  /// The stiff damping is refused over ranks before any scene is built (refusal()).
  void set_stiff_damping_solver(const grains::StiffDampingSolver&) {}
  grains::TimeStepLimit time_step_limit() const { return d_->time_step_limit(); }
  void set_time_step(double dt) { d_->set_time_step(dt); }
  void initialize() {
    d_->initialize();
    started();
  }
  void run(std::size_t steps) {
    d_->run(steps);
    started();
  }
  double time() const noexcept { return d_->time(); }
  double time_step() const noexcept { return d_->time_step(); }
  std::size_t step_count() const noexcept { return d_->step_count(); }
  std::size_t rebuild_count() const noexcept { return d_->rebuild_count(); }
  std::size_t body_count() const noexcept { return d_->body_count(); }

  const grains::BodyArrays& bodies() const {
    refresh();
    return bodies_;
  }
  /// Before initialize(): the added spheres' radii only (all the checks before it read).
  const grains::SphereArrays& spheres() const {
    if (!started_) return added_;
    refresh();
    return spheres_;
  }
  std::size_t contact_count() const {
    refresh();
    return counts_.first;
  }
  std::size_t wall_contact_count() const {
    refresh();
    return counts_.second;
  }
  grains::EnergyReport energy() const { return d_->energy(); }
  template <class Visit>
  void for_each_contact(Visit&& visit) const {
    d_->for_each_contact(visit);
  }
  Eigen::Vector3d long_range_force(std::size_t i) const requires has_long_range {
    if (lr_.empty()) lr_ = d_->gather_long_range_forces();
    return lr_[i];
  }
  /// Not sampled over ranks (run.txt says so).
  const grains::RotationReport& last_rotation_report() const noexcept { return rotation_; }
  const grains::StiffDampingReport& stiff_damping_report() const noexcept { return stiff_; }
  template <class File, class Extra>
  void save_checkpoint(const File& file, Extra&& extra) const {
    d_->checkpoint(file, extra);
  }
  template <class File, class Extra>
  void load_checkpoint(const File& file, Extra&& extra) {
    d_->resume(file, extra);
    started();
  }

 private:
  void started() {
    started_ = true;
    fresh_ = false;
    lr_.clear();
  }
  void refresh() const {
    if (fresh_) return;
    bodies_ = d_->gather_bodies();
    spheres_ = d_->gather_spheres();
    counts_ = d_->contact_counts();
    fresh_ = true;
  }

  std::unique_ptr<D> d_;
  grains::SphereArrays added_;
  bool started_ = false;
  mutable bool fresh_ = false;
  mutable grains::BodyArrays bodies_;
  mutable grains::SphereArrays spheres_;
  mutable std::pair<std::size_t, std::size_t> counts_;
  mutable std::vector<Eigen::Vector3d> lr_;
  grains::RotationReport rotation_;
  grains::StiffDampingReport stiff_;
};

/// What the distributed step cannot run, named by its flag (empty: nothing); `provided`: the
/// thread level MPI gives.
std::string refusal(const Options& o, int provided) {
  if (o.stiff_damping)
    return "--stiff-damping cannot run over MPI ranks: its implicit solve is one system over all "
           "contacts, not decomposed over ranks yet; run it without mpirun (one process, "
           "--threads T), or drop --stiff-damping";
  if (o.realizations > 1)
    return "--realizations " + std::to_string(o.realizations) +
           ": a run over MPI ranks spreads one realization over them; run the realizations "
           "without mpirun (they share its threads), or one mpirun per realization (--seed)";
  if (o.threads && *o.threads > 1 && provided < MPI_THREAD_FUNNELED)
    return "--threads " + std::to_string(*o.threads) +
           ": threads per MPI rank need MPI's thread level MPI_THREAD_FUNNELED, which this MPI "
           "library does not give (level " +
           std::to_string(provided) +
           "); give more ranks (mpirun -np R) instead, or drop --threads";
  return {};
}

void check(int rc, const char* call) {
  if (rc != MPI_SUCCESS)
    throw std::runtime_error(std::string("triplet_packing: ") + call + " failed");
}

}  // namespace

/// main.cpp's path where the launcher started R > 1 ranks, or a run checkpointed over ranks is
/// resumed on one process (MPI then starts as a singleton).
int run_over_ranks(int argc, char** argv) {
  // Messages once: the other ranks print nothing (every refusal and failure is every rank's).
  const char* launched_rank = std::getenv("OMPI_COMM_WORLD_RANK");
  if (!launched_rank) launched_rank = std::getenv("PMI_RANK");
  if (launched_rank && std::atoi(launched_rank) != 0) {
    if (!std::freopen("/dev/null", "w", stdout) || !std::freopen("/dev/null", "w", stderr))
      return 1;
  }
  // MPI_THREAD_FUNNELED: with --threads T > 1 each rank's passes run on T threads, and only the
  // thread that started MPI calls it (between the teams).
  int initialized = 0, provided = MPI_THREAD_SINGLE;
  MPI_Initialized(&initialized);
  if (!initialized &&
      MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
    std::fprintf(stderr, "%s: error: MPI_Init_thread failed\n", program);
    return 1;
  }
  MPI_Query_thread(&provided);
  Ranks ranks;
  MPI_Comm_rank(MPI_COMM_WORLD, &ranks.rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks.size);
  ranks.max = [](int v) {
    check(MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD), "MPI_Allreduce");
    return v;
  };
  ranks.sum = [&ranks](double v) {  // in rank order: the same sum on every rank
    std::vector<double> all(static_cast<std::size_t>(ranks.size));
    check(MPI_Allgather(&v, 1, MPI_DOUBLE, all.data(), 1, MPI_DOUBLE, MPI_COMM_WORLD),
          "MPI_Allgather");
    double s = 0.0;
    for (double x : all) s += x;
    return s;
  };
  ranks.from_root = [&ranks](std::string text) {
    int n = ranks.rank == 0 ? static_cast<int>(text.size()) : 0;
    check(MPI_Bcast(&n, 1, MPI_INT, 0, MPI_COMM_WORLD), "MPI_Bcast");
    text.resize(static_cast<std::size_t>(n));
    check(MPI_Bcast(text.data(), n, MPI_CHAR, 0, MPI_COMM_WORLD), "MPI_Bcast");
    return text;
  };
  ranks.gather_shares = [&ranks](char* all, std::size_t n, std::size_t bytes) {
    // Counted in items of `bytes` bytes (a count of bytes would pass int's range first).
    MPI_Datatype item;
    check(MPI_Type_contiguous(static_cast<int>(bytes), MPI_BYTE, &item), "MPI_Type_contiguous");
    check(MPI_Type_commit(&item), "MPI_Type_commit");
    std::vector<int> counts(static_cast<std::size_t>(ranks.size)), displs(counts.size());
    for (int r = 0; r < ranks.size; ++r) {
      const auto [first, last] = Ranks::share(n, r, ranks.size);
      counts[static_cast<std::size_t>(r)] = static_cast<int>(last - first);
      displs[static_cast<std::size_t>(r)] = static_cast<int>(first);
    }
    const int rc = MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, all, counts.data(),
                                  displs.data(), item, MPI_COMM_WORLD);
    MPI_Type_free(&item);
    check(rc, "MPI_Allgatherv");
  };
  ranks.gather_strings = [&ranks](std::span<std::string> mine, std::vector<std::string>& all) {
    // Point to point in rank order, each string its own messages of at most 1 GiB (MPI's counts
    // are ints), received where it ends up.
    constexpr std::size_t most = std::size_t{1} << 30;
    const std::size_t k = mine.size();
    std::vector<std::uint64_t> mine_sizes(k), sizes(k * static_cast<std::size_t>(ranks.size));
    for (std::size_t j = 0; j < k; ++j) mine_sizes[j] = mine[j].size();
    check(MPI_Gather(mine_sizes.data(), static_cast<int>(k), MPI_UINT64_T, sizes.data(),
                     static_cast<int>(k), MPI_UINT64_T, 0, MPI_COMM_WORLD),
          "MPI_Gather");
    if (ranks.rank != 0) {
      for (const std::string& m : mine)
        for (std::size_t at = 0; at < m.size(); at += most)
          check(MPI_Send(m.data() + at, static_cast<int>(std::min(most, m.size() - at)), MPI_CHAR,
                         0, 0, MPI_COMM_WORLD),
                "MPI_Send");
      return;
    }
    all.resize(sizes.size());
    for (std::size_t j = 0; j < k; ++j) all[j].swap(mine[j]);
    for (std::size_t i = k; i < all.size(); ++i) {
      all[i].resize(sizes[i]);
      for (std::size_t at = 0; at < sizes[i]; at += most)
        check(MPI_Recv(all[i].data() + at, static_cast<int>(std::min(most, sizes[i] - at)),
                       MPI_CHAR, static_cast<int>(i / k), 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
              "MPI_Recv");
    }
  };
  const int rc = tool_main(
      argc, argv,
      [&](const Options& o) {
        if (const std::string why = refusal(o, provided); !why.empty()) throw UsageError(why);
        // A folder checkpointed on one process continues there: its state holds no record that the
        // ranks could take with its bits (docs/mpi.md, "Checkpoints").
        if (o.resume && resumes_from_checkpoint(o, 0))
          ranks.on_root([&] {
            if (!written_over_ranks(checkpoint_path(o, 0)))
              throw UsageError("--resume " + o.out.string() + ": " +
                               checkpoint_path(o, 0).string() +
                               " was written by a run on one process (grains::Simulation), whose "
                               "state ranks cannot continue with its bits; continue it without "
                               "mpirun, or run it again over ranks with --overwrite");
          });
        if (o.wall_cohesion) return run_all<OverRanks<SimCohesiveWalls>>(o, ranks);
        return o.epsilon > 0.0 ? run_all<OverRanks<SimCohesive>>(o, ranks)
                               : run_all<OverRanks<SimDry>>(o, ranks);
      },
      ranks);
  // A failed run (exit code 1) may have failed on rank 0 alone (a file it could not write) while
  // the others wait in a collective call: it ends them all.
  if (rc == 1) MPI_Abort(MPI_COMM_WORLD, 1);
  MPI_Finalize();
  return rc;
}
