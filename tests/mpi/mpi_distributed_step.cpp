// grains::mpi::DistributedSimulation on R ranks (run by CTest at 1 to 4 ranks) against the serial
// grains::Simulation of the same scene, which every rank also runs: bodies thrown into a box
// under a strong gravity, so that contacts form and end within a few steps and bodies cross the
// ranks' tiles. After every 40 steps, every array of every body (positions, orientations,
// velocities, angular velocities, forces, torques) and every live contact's history (sphere
// pairs and walls, keyed by the sphere numbering of the serial run's store) must be
// bit-identical to the serial run's; the scene must have made and ended contacts and moved
// bodies between ranks (on R > 1). The spheres and the paper's triplets (which turn by the default
// rotation scheme, whose state travels with them) run with the ranks' cuts following the model's
// weights (deterministic: they must have moved on R > 1), the tetrahedra with the default
// measured balance, the spheres once more with fixed cuts, and the triplets glued by Eq. 9 (its
// pairs cross the ranks: the ghost width covers its cut-off). At each comparison the energy report
// must be bit-identical too. Checkpoints (spheres, glued triplets) written on 1 to R ranks must be
// byte-identical, and resumed on each rank count must end bit-identical to the serial run that
// never stopped; checkpoints of another scene are refused. Then a NaN force on one body (a
// field that poisons one body at one step) must stop every rank with the message the serial run
// stops with. Exit status 0 when every check holds on every rank.
//
// With `--threads T` (MPI started at MPI_THREAD_FUNNELED) each rank runs its passes on T threads
// (every body a share of its own: set_min_bodies_per_thread(1)): the spheres, the tetrahedra and
// the glued triplets compared as above, and the glued triplets' checkpoints, all with the serial
// run's bits on one thread; a team of T threads must have run on some rank. Without it,
// set_threads(2) must be refused where MPI gives less than MPI_THREAD_FUNNELED.
#include <mpi.h>
#include <unistd.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <grains/boundary/box_walls.hpp>
#include <grains/boundary/gravity.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/contact/implicit_damping.hpp>
#include <grains/core/parallel.hpp>
#include <grains/engine/scene_checkpoint.hpp>
#include <grains/longrange/coarse_lennard_jones.hpp>
#include <grains/mpi/distributed_simulation.hpp>
#include <grains/neighbor/linked_cells.hpp>
#include <grains/particle/primary_sphere.hpp>
#include <grains/particle/sphere.hpp>
#include <grains/rotation/default.hpp>
#include <grains/simulation.hpp>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "../step/particles.hpp"
#include "mpi_program.hpp"

namespace {

using grains::contact::ContactHistory;
using grains_mpi_test::same_bits;

/// A field that makes the force on the bodies with lo <= x < hi NaN at its call number `at`
/// (never, where at < 0): one rank's failure on demand. Its calls are the force evaluations.
struct Poison {
  double lo = 0.0, hi = 0.0;  ///< [m]
  long at = -1;
  mutable long calls = 0;
  void add_forces(grains::BodyArrays& b) const {
    if (calls++ != at) return;
    for (std::size_t i = 0; i < b.size(); ++i)
      if (b.x[i] >= lo && b.x[i] < hi) b.fx[i] = std::numeric_limits<double>::quiet_NaN();
  }
  double potential_energy(const grains::BodyArrays&) const { return 0.0; }
  void add_potential_energy(const grains::BodyArrays&, grains::ExactSum&, std::size_t,
                            std::size_t) const {}  // no potential: no terms
  void validate() const {}
  template <class Archive>
  void checkpoint(Archive&) {}
};

constexpr double radius = 0.3e-6;  // [m]
const Eigen::Vector3d box{4.5e-6, 3.0e-6, 6.0e-6};

grains::HertzMindlin law() {
  // The pile tests' material (tests/step/pile.hpp): impacts far past Hertz's small-strain limit,
  // accepted for a test of the numerics.
  return grains::HertzMindlin{.young_modulus = 1e8,
                              .poisson_ratio = 0.3,
                              .friction = 0.3,
                              .restitution = 0.5,
                              .max_overlap_ratio = 10.0};
}
grains::BoxWalls walls() { return {.lower = Eigen::Vector3d::Zero(), .upper = box}; }
/// grains::Gravity that notes the largest team of threads of a step that added it (each thread
/// adds it to its own share: parallel::seat is the step's team), so that a run with threads per
/// rank can tell that it ran on several.
struct TeamGravity : grains::Gravity {
  static inline std::atomic<int> largest_team{0};
  using grains::Gravity::add_forces;
  void add_forces(grains::BodyArrays& b, std::size_t first, std::size_t last) const {
    const int team = grains::parallel::seat.team;
    for (int was = largest_team.load();
         was < team && !largest_team.compare_exchange_weak(was, team);)
      ;
    grains::Gravity::add_forces(b, first, last);
  }
};
TeamGravity gravity() { return TeamGravity{{{0.0, 0.0, -5e6}}}; }

template <class Particle>
using Serial = grains::Simulation<Particle, grains::HertzMindlin, grains::LinkedCells,
                                  grains::BoxWalls, TeamGravity, Poison>;
template <class Particle>
using Distributed =
    grains::mpi::DistributedSimulation<Particle, grains::HertzMindlin, grains::LinkedCells,
                                       grains::BoxWalls, TeamGravity, Poison>;

grains::Sphere sphere() { return grains::Sphere(radius, 2500.0); }

/// The scene, the same on every rank: particles on a jittered lattice of 0.75 um cells with random
/// velocities up to 6 m/s (and random orientations).
template <class Sim, class Particle>
void add_scene(Sim& sim, const Particle& shape, double dt) {
  std::mt19937_64 rng(2026);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double cell = 0.75e-6;
  for (int k = 0; k < 7; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 6; ++i) {
        const Eigen::Vector3d x = Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5) * cell +
                                  Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.05e-6;
        const Eigen::Vector3d v = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 3.4;
        const Eigen::Quaterniond q =
            Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng) + 1.5).normalized();
        sim.add_particle(shape, x, q, v);
      }
  sim.set_expected_impact_speed(12.0);
  sim.set_time_step(dt);
}

template <class Particle>
Serial<Particle> serial(const Poison& p) {
  Serial<Particle> s(law(), grains::LinkedCells{}, walls(), gravity(), p);
  s.set_threads(1);
  return s;
}
template <class Particle>
Distributed<Particle> distributed(const Poison& p) {
  return Distributed<Particle>(MPI_COMM_WORLD, law(), grains::LinkedCells{}, walls(), gravity(), p);
}

/// The same scene with Eq. 9's cohesion between the bodies' centres: its window (0.6 to 0.9 um)
/// holds the lattice's first neighbours, so the glue acts from the first step.
grains::CoarseLennardJones glue() {
  return {.epsilon = 2e-15, .effective_radius = 0.3e-6, .omega_dt = 0.1};
}
template <class Particle>
using SerialGlued =
    grains::Simulation<Particle, grains::HertzMindlin, grains::LinkedCells, grains::BoxWalls,
                       TeamGravity, Poison, grains::CoarseLennardJones>;
template <class Particle>
using DistributedGlued =
    grains::mpi::DistributedSimulation<Particle, grains::HertzMindlin, grains::LinkedCells,
                                       grains::BoxWalls, TeamGravity, Poison,
                                       grains::CoarseLennardJones>;
/// The default scheme with one more per-body state, kept in a std::vector: the distributed step
/// cannot carry it with migrating bodies and must refuse it by name.
struct LeapfrogWithVectorState : grains::ImplicitQuaternionLeapfrog {
  std::vector<double> extra;
  template <class Archive>
  void checkpoint(Archive& a) {
    grains::ImplicitQuaternionLeapfrog::checkpoint(a);
    a.state("extra", extra);
  }
};

/// The two kinds of scene compare() runs: plain, and with the glue.
template <class Particle, bool Glued>
struct Scene {
  using S = std::conditional_t<Glued, SerialGlued<Particle>, Serial<Particle>>;
  using D = std::conditional_t<Glued, DistributedGlued<Particle>, Distributed<Particle>>;
  static S serial() {
    if constexpr (Glued) {
      S s(law(), grains::LinkedCells{}, walls(), gravity(), Poison{}, glue());
      s.set_threads(1);
      return s;
    } else {
      return ::serial<Particle>({});
    }
  }
  static D distributed() {
    if constexpr (Glued)
      return D(MPI_COMM_WORLD, law(), grains::LinkedCells{}, walls(), gravity(), Poison{}, glue());
    else
      return ::distributed<Particle>({});
  }
};

/// The serial run's live contacts as its checkpoint names them (keys and histories in its stored
/// sphere numbering), read by an archive that keeps those fields and ignores the rest.
struct Grab {
  std::vector<grains::SpherePair> keys;
  std::vector<ContactHistory> history, wall_history;
  std::vector<std::uint8_t> active, wall_active;
  std::vector<std::uint32_t> wall_candidates;
  std::vector<std::size_t> wall_offsets;
};
struct GrabArchive {
  Grab& g;
  void section(std::string_view) {}
  template <class T>
  void param(std::string_view, const T&, const char* = nullptr) {}
  template <class T>
  void state(std::string_view name, const T& v) {
    take(name, "keys", g.keys, v);
    take(name, "history", g.history, v);
    take(name, "active", g.active, v);
    take(name, "wall_candidates", g.wall_candidates, v);
    take(name, "wall_offsets", g.wall_offsets, v);
    take(name, "wall_history", g.wall_history, v);
    take(name, "wall_active", g.wall_active, v);
  }
  template <class Into, class T>
  static void take(std::string_view name, std::string_view want, Into& into, const T& v) {
    if constexpr (std::is_same_v<Into, T>)
      if (name == want) into = v;
  }
};
struct GrabFile {
  Grab* into;
};

}  // namespace

template <>
struct grains::detail::SceneFile<GrabFile> {
  template <class Fields, class Extra>
  static void save(const GrabFile& file, Fields&& fields, Extra&) {
    GrabArchive a{*file.into};
    fields(a);
  }
};

namespace {

using Record = grains::mpi::ContactRecord<ContactHistory>;

template <class Serial>
std::vector<Record> serial_contacts(const Serial& s) {
  Grab g;
  s.save_checkpoint(GrabFile{&g});
  std::vector<Record> out;
  for (std::size_t p = 0; p < g.keys.size(); ++p)
    if (g.active[p]) out.push_back({g.keys[p].i, g.keys[p].j, g.history[p]});
  for (std::size_t k = 0; k + 1 < g.wall_offsets.size(); ++k)
    for (std::size_t m = g.wall_offsets[k]; m < g.wall_offsets[k + 1]; ++m)
      if (g.wall_active[m])
        out.push_back({Record::wall_flag | k, g.wall_candidates[m], g.wall_history[m]});
  std::sort(out.begin(), out.end(), [](const Record& x, const Record& y) {
    return x.a < y.a || (x.a == y.a && x.b < y.b);
  });
  return out;
}

struct Checker {
  int rank, ranks, failures = 0;
  void fail(const std::string& what) {
    if (failures < 20) std::printf("rank %d of %d: %s\n", rank, ranks, what.c_str());
    ++failures;
  }
  void same_bodies(const grains::BodyArrays& got, const grains::BodyArrays& want,
                   const std::string& when) {
    if (got.size() != want.size()) return fail(when + ": body count");
    const auto g = got.arrays();
    const auto w = want.arrays();
    for (std::size_t i = 0; i < want.size(); ++i)
      for (std::size_t k = 0; k < g.size(); ++k)
        if (!same_bits((*g[k])[i], (*w[k])[i]))
          return fail(when + ": body " + std::to_string(i) + " " +
                      grains::BodyArrays::array_names[k] + " differs (" +
                      std::to_string((*g[k])[i]) + " vs " + std::to_string((*w[k])[i]) + ")");
  }
  void same_energies(const grains::EnergyReport& got, const grains::EnergyReport& want,
                     const std::string& when) {
    const std::array<std::pair<const char*, double grains::EnergyReport::*>, 8> fields{{
        {"kinetic_translation", &grains::EnergyReport::kinetic_translation},
        {"kinetic_rotation", &grains::EnergyReport::kinetic_rotation},
        {"field_potential", &grains::EnergyReport::field_potential},
        {"elastic", &grains::EnergyReport::elastic},
        {"long_range", &grains::EnergyReport::long_range},
        {"dissipated_damping", &grains::EnergyReport::dissipated_damping},
        {"dissipated_friction", &grains::EnergyReport::dissipated_friction},
        {"long_range_jumps", &grains::EnergyReport::long_range_jumps},
    }};
    for (const auto& [field, member] : fields)
      if (!same_bits(got.*member, want.*member)) {
        char m[160];
        std::snprintf(m, sizeof m, ": the energy %s differs (%.17g J, serial %.17g J)", field,
                      got.*member, want.*member);
        return fail(when + m);
      }
  }
  void same_contacts(const std::vector<Record>& got, const std::vector<Record>& want,
                     const std::string& when) {
    if (got.size() != want.size())
      return fail(when + ": " + std::to_string(got.size()) + " live contacts, serial " +
                  std::to_string(want.size()));
    for (std::size_t c = 0; c < want.size(); ++c) {
      if (got[c].a != want[c].a || got[c].b != want[c].b)
        return fail(when + ": contact " + std::to_string(c) + " keys differ");
      if (std::memcmp(&got[c].history, &want[c].history, sizeof(ContactHistory)) != 0)
        return fail(when + ": the history of contact (" + std::to_string(want[c].a) + ", " +
                    std::to_string(want[c].b) + ") differs");
    }
  }
};

/// Which pairs touch (sphere pairs only), for counting contacts that end.
std::vector<std::pair<std::uint64_t, std::uint64_t>> touching(const std::vector<Record>& c) {
  std::vector<std::pair<std::uint64_t, std::uint64_t>> t;
  for (const Record& r : c)
    if (!r.wall()) t.emplace_back(r.a, r.b);
  return t;
}

/// Half the largest safe step of the scene of `shape`s [s].
template <class Sc, class Particle>
double half_limit(const Particle& shape) {
  typename Sc::S probe = Sc::serial();
  add_scene(probe, shape, 1.0);
  return 0.5 * probe.time_step_limit().max_dt;
}

/// `threads` threads per rank on d, each body a share of its own (at least one team of them must
/// run: team_ran).
template <class D>
void use_threads(D& d, int threads) {
  if (threads == 1) return;
  d.set_threads(threads);
  d.set_min_bodies_per_thread(1);
}
/// Whether a team of `threads` threads ran on some rank since the last call (always with one).
/// Collective.
bool team_ran(int threads) {
  int largest = TeamGravity::largest_team.exchange(0);
  MPI_Allreduce(MPI_IN_PLACE, &largest, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return threads == 1 || largest == threads;
}

/// The bit-for-bit comparison on one scene of `shape`s, with `threads` threads per rank.
template <bool Glued = false, class Particle>
void compare(Checker& check, const Particle& shape, const char* name, int ranks,
             grains::mpi::Balance balance, int threads = 1) {
  using Sc = Scene<Particle, Glued>;
  const double dt = half_limit<Sc>(shape);
  constexpr int steps = 1200, every = 100;
  typename Sc::S ref = Sc::serial();
  typename Sc::D dist = Sc::distributed();
  add_scene(ref, shape, dt);
  add_scene(dist, shape, dt);
  use_threads(dist, threads);
  team_ran(1);  // counted from here
  dist.set_balance(balance);
  // The model's cuts move wherever they differ, so that they move often (the default tolerance
  // waits for a gain of 5 %).
  if (balance == grains::mpi::Balance::model) dist.set_balance_tolerance(0.0);
  ref.initialize();
  dist.initialize();
  if constexpr (Glued) {
    // The glue matters: most bodies feel it at t0, the strongest at least a tenth of its weight.
    std::size_t glued = 0;
    double strongest = 0.0;
    for (std::size_t i = 0; i < ref.bodies().size(); ++i) {
      const double f = ref.long_range_force(i).norm();
      glued += f > 0.0;
      strongest = std::max(strongest, f);
    }
    if (2 * glued < ref.bodies().size() ||
        strongest < 0.1 * shape.mass() * gravity().acceleration.norm())
      check.fail(std::string(name) + ": the glue is too weak to test (" + std::to_string(glued) +
                 " bodies feel it, the strongest " +
                 std::to_string(strongest / (shape.mass() * gravity().acceleration.norm())) +
                 " of its weight)");
  }
  check.same_energies(dist.energy(), ref.energy(), std::string(name) + ", at t0");
  std::size_t ended = 0, formed = 0, most = 0;
  auto before = touching(serial_contacts(ref));
  for (int n = 1; n <= steps; ++n) {
    ref.step();
    dist.step();
    const auto now = touching(serial_contacts(ref));
    for (const auto& p : before) ended += !std::binary_search(now.begin(), now.end(), p);
    for (const auto& p : now) formed += !std::binary_search(before.begin(), before.end(), p);
    most = std::max(most, now.size());
    before = now;
    if (n % every == 0 || n == 1) {
      const std::string when = std::string(name) + ", after step " + std::to_string(n);
      check.same_bodies(dist.gather_bodies(), ref.bodies(), when);
      check.same_contacts(dist.gather_contacts(), serial_contacts(ref), when);
      check.same_energies(dist.energy(), ref.energy(), when);
    }
  }
  // The energies compared are not trivial: the contacts stored and dissipated energy, and the
  // glue's potential worked.
  const grains::EnergyReport e = ref.energy();
  if (!(e.dissipated_damping > 0.0 && e.dissipated_friction > 0.0 && e.kinetic_rotation > 0.0))
    check.fail(std::string(name) + ": no damping, friction or rotation to compare");
  if (Glued && !(e.long_range < 0.0 && e.long_range_jumps != 0.0))
    check.fail(std::string(name) + ": the glue's energy and jumps are not there to compare");
  unsigned long arrived = dist.arrived_count(), all_arrived = 0;
  MPI_Allreduce(&arrived, &all_arrived, 1, MPI_UNSIGNED_LONG, MPI_SUM, MPI_COMM_WORLD);
  if (check.rank == 0)
    std::printf(
        "%s, %d ranks x %d threads: %zu bodies, dt %.3g s, %d steps: %zu contacts formed, %zu "
        "ended, at most %zu at once; %zu rebuilds (serial %zu), the cuts moved at %zu; %lu bodies "
        "changed rank\n",
        name, ranks, threads, dist.body_count(), dt, steps, formed, ended, most,
        dist.rebuild_count(), ref.rebuild_count(), dist.recut_count(), all_arrived);
  if (!team_ran(threads))
    check.fail(std::string(name) + ": no rank ran a team of " + std::to_string(threads) +
               " threads");
  if (formed < 100 || ended < 50)
    check.fail(std::string(name) + ": too few contacts formed and ended to test them");
  if (ranks > 1 && all_arrived < 5) check.fail(std::string(name) + ": too few bodies changed rank");
  if (dist.rebuild_count() < 3) check.fail(std::string(name) + ": too few rebuilds");
  if (balance == grains::mpi::Balance::fixed && dist.recut_count() != 0)
    check.fail(std::string(name) + ": the fixed cuts moved");
  if (balance == grains::mpi::Balance::model && ranks > 1 && dist.recut_count() == 0)
    check.fail(std::string(name) + ": the cuts never moved");
}

/// A scene's distributed run on communicator `comm`, with a friction of `friction`.
template <class Particle, bool Glued>
typename Scene<Particle, Glued>::D on(MPI_Comm comm, double friction = 0.3) {
  using D = typename Scene<Particle, Glued>::D;
  grains::HertzMindlin l = law();
  l.friction = friction;
  if constexpr (Glued)
    return D(comm, l, grains::LinkedCells{}, walls(), gravity(), Poison{}, glue());
  else
    return D(comm, l, grains::LinkedCells{}, walls(), gravity(), Poison{});
}

/// The first r ranks of the world (MPI_COMM_NULL on the others), freed with its scope.
struct FirstRanks {
  MPI_Comm comm = MPI_COMM_NULL;
  FirstRanks(int r, int rank) {
    MPI_Comm_split(MPI_COMM_WORLD, rank < r ? 0 : MPI_UNDEFINED, rank, &comm);
  }
  FirstRanks(const FirstRanks&) = delete;
  FirstRanks& operator=(const FirstRanks&) = delete;
  ~FirstRanks() {
    if (comm != MPI_COMM_NULL) MPI_Comm_free(&comm);
  }
};

std::vector<char> file_bytes(const std::string& path) {
  std::vector<char> out;
  if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;)
      out.insert(out.end(), buf, buf + n);
    std::fclose(f);
  }
  return out;
}

/// Checkpoints over ranks, on a scene of `shape`s: the scene is written after n1 steps on each
/// rank count r = 1 ... R (the world's first r ranks), the files must be byte-identical; the
/// R-rank file is resumed on each r and stepped n2 more steps: every array, contact history and
/// energy bit-identical to the serial run that never stopped (the energies also right after the
/// resume). With the glue, then the refusals: another scene type, another parameter, a missing
/// file, a scene with particles.
template <bool Glued, class Particle>
void checkpoints(Checker& check, int ranks, const Particle& shape, const char* name,
                 int threads = 1) {
  using Sc = Scene<Particle, Glued>;
  const double dt = half_limit<Sc>(shape);
  constexpr int n1 = 400, n2 = 400;
  typename Sc::S ref = Sc::serial();
  add_scene(ref, shape, dt);
  ref.run(n1);
  const grains::EnergyReport at_save = ref.energy();
  ref.run(n2);
  // Rank 0's process id names the files (another run of this test may write beside this one).
  long id = static_cast<long>(getpid());
  MPI_Bcast(&id, 1, MPI_LONG, 0, MPI_COMM_WORLD);
  const auto file = [&](int r) {
    return (std::filesystem::temp_directory_path() /
            ("grains-mpi-checkpoint-" + std::to_string(id) + "-" + std::to_string(Glued) + "-" +
             std::to_string(r) + ".grains"))
        .string();
  };
  for (int r = 1; r <= ranks; ++r) {
    const FirstRanks sub(r, check.rank);
    if (sub.comm == MPI_COMM_NULL) continue;
    auto d = on<Particle, Glued>(sub.comm);
    add_scene(d, shape, dt);
    use_threads(d, threads);
    d.set_balance(grains::mpi::Balance::model);  // cuts that move: the file must not show it
    d.set_balance_tolerance(0.0);
    d.run(n1);
    d.checkpoint(file(r));
  }
  MPI_Barrier(MPI_COMM_WORLD);
  if (check.rank == 0) {
    const std::vector<char> want = file_bytes(file(ranks));
    if (want.size() < 1000)
      check.fail("the checkpoint on " + std::to_string(ranks) + " ranks is missing");
    std::printf(
        "%s: the checkpoint after %d steps: %zu bytes, written on 1 to %d ranks x %d "
        "threads\n",
        name, n1, want.size(), ranks, threads);
    for (int r = 1; r < ranks; ++r)
      if (file_bytes(file(r)) != want)
        check.fail("the checkpoints written on " + std::to_string(r) + " and " +
                   std::to_string(ranks) + " ranks differ");
  }
  for (int r = 1; r <= ranks; ++r) {
    const FirstRanks sub(r, check.rank);
    if (sub.comm == MPI_COMM_NULL) continue;
    auto d = on<Particle, Glued>(sub.comm);
    use_threads(d, threads);
    d.resume(file(ranks));
    const std::string when = std::string(name) + ", resumed on " + std::to_string(r) +
                             " ranks from " + std::to_string(ranks);
    check.same_energies(d.energy(), at_save, when + ", at once");
    d.run(n2);
    check.same_bodies(d.gather_bodies(), ref.bodies(), when + ", at the end");
    check.same_contacts(d.gather_contacts(), serial_contacts(ref), when + ", at the end");
    check.same_energies(d.energy(), ref.energy(), when + ", at the end");
    if (d.step_count() != static_cast<std::size_t>(n1 + n2) || !same_bits(d.time(), ref.time()))
      check.fail(when + ": the step count or the time differs");
  }
  // Refusals, on every rank alike, naming what differs.
  if (!team_ran(threads)) check.fail(std::string(name) + ": no team of threads ran");
  if constexpr (Glued) {
    const auto refused = [&](auto&& resume, const std::string& want, const char* what) {
      std::string got;
      try {
        resume();
      } catch (const std::exception& e) {
        got = e.what();
      }
      if (got.find(want) == std::string::npos)
        check.fail(std::string(what) + " was not refused with '" + want + "': '" + got + "'");
    };
    refused(
        [&] {
          Distributed<Particle> plain = distributed<Particle>({});
          plain.resume(file(ranks));
        },
        "scene", "a checkpoint of another scene type");
    refused(
        [&] {
          auto other = on<Particle, Glued>(MPI_COMM_WORLD, 0.4);
          other.resume(file(ranks));
        },
        "friction", "a checkpoint with another friction");
    refused(
        [&] {
          auto none = on<Particle, Glued>(MPI_COMM_WORLD);
          none.resume(file(ranks) + ".missing");
        },
        "cannot open", "a missing checkpoint");
    refused(
        [&] {
          auto full = on<Particle, Glued>(MPI_COMM_WORLD);
          add_scene(full, shape, dt);
          full.resume(file(ranks));
        },
        "no particles", "a resume into a scene with particles");
  }
  MPI_Barrier(MPI_COMM_WORLD);
  if (check.rank == 0)
    for (int r = 1; r <= ranks; ++r) std::remove(file(r).c_str());
}

}  // namespace

int main(int argc, char** argv) {
  const int threads = argc == 3 && std::string(argv[1]) == "--threads" ? std::atoi(argv[2]) : 1;
  if (threads < 1 || (argc != 1 && threads == 1)) {
    std::fprintf(stderr, "usage: %s [--threads T > 1]\n", argv[0]);
    return 2;
  }
  const grains_mpi_test::World world(argc, argv, threads > 1);
  Checker check{world.rank, world.ranks};
  using grains::mpi::Balance;
  if (threads > 1) {
    // T threads per rank: the spheres (model cuts), the tetrahedra (measured cuts, from the
    // rank's CPU time on all its threads) and the glued triplets (turning, Eq. 9), bit for bit
    // against the serial run on one thread; the glued triplets' checkpoints written and resumed
    // on T threads per rank.
    if (world.provided < MPI_THREAD_FUNNELED)
      check.fail("MPI_Init_thread gave less than MPI_THREAD_FUNNELED");
    compare(check, sphere(), "spheres", world.ranks, Balance::model, threads);
    compare(check, grains::test::Tetra{.r = 0.13e-6}, "tetrahedra", world.ranks, Balance::measured,
            threads);
    compare<true>(check, grains::test::PaperTriplet{}, "glued triplets", world.ranks,
                  Balance::model, threads);
    checkpoints<true>(check, world.ranks, grains::test::PaperTriplet{}, "glued triplets", threads);
    return world.all_failures(check.failures) == 0 ? 0 : 1;
  }
  // Threads per rank need MPI_THREAD_FUNNELED: where MPI gives less (MPI_Init gives
  // MPI_THREAD_SINGLE in Open MPI), set_threads(2) is refused, naming the level, and the thread
  // count stays; where it gives more, it is taken; without OpenMP it is refused, naming OpenMP.
  {
    Distributed<grains::Sphere> d = distributed<grains::Sphere>({});
    std::string what;
    try {
      d.set_threads(2);
    } catch (const std::invalid_argument& e) {
      what = e.what();
    }
    const auto names = [&](const char* s) { return what.find(s) != std::string::npos; };
    const bool right = !grains::parallel::available ? names("OpenMP") && d.threads() == 1
                       : world.provided < MPI_THREAD_FUNNELED
                           ? names("MPI_THREAD_FUNNELED") && d.threads() == 1
                           : what.empty() && d.threads() == 2;
    if (!right)
      check.fail("set_threads(2) at MPI's thread level " + std::to_string(world.provided) + ": '" +
                 what + "', " + std::to_string(d.threads()) + " thread(s)");
  }
  // Bit for bit against the serial run, through contacts forming and ending and bodies changing
  // rank: spheres, and clumps of four spheres.
  compare(check, sphere(), "spheres", world.ranks, Balance::model);
  compare(check, sphere(), "spheres, fixed cuts", world.ranks, Balance::fixed);
  // Four-sphere clumps of isotropic inertia, which turn by the isotropic path and whose spheres
  // lie on several ranks' tiles.
  compare(check, grains::test::Tetra{.r = 0.13e-6}, "tetrahedra", world.ranks, Balance::measured);
  // The paper's triplets, anisotropic: they turn by the default scheme
  // (ImplicitQuaternionLeapfrog), whose per-body state travels with them between ranks.
  compare(check, grains::test::PaperTriplet{}, "triplets", world.ranks, Balance::model);
  // The triplets glued by Eq. 9 (the paper's scene): the pairs within its cut-off cross the ranks.
  compare<true>(check, grains::test::PaperTriplet{}, "glued triplets", world.ranks, Balance::model);
  // Checkpoints written on 1 ... R ranks, byte-identical, resumed on each: spheres (isotropic)
  // and the glued triplets (turning, Eq. 9), with the refusals.
  checkpoints<false>(check, world.ranks, sphere(), "spheres");
  checkpoints<true>(check, world.ranks, grains::test::PaperTriplet{}, "glued triplets");

  // A tolerance that is not a fraction >= 0 is refused, naming itself.
  {
    Distributed<grains::Sphere> d = distributed<grains::Sphere>({});
    std::string what;
    try {
      d.set_balance_tolerance(-0.1);
    } catch (const std::invalid_argument& e) {
      what = e.what();
    }
    if (what.find("set_balance_tolerance") == std::string::npos)
      check.fail("a negative balance tolerance was not refused by name: '" + what + "'");
  }

  // A rotation scheme whose per-body state cannot travel is refused at initialize, naming it.
  {
    grains::mpi::DistributedSimulation<grains::test::PaperTriplet, grains::HertzMindlin,
                                       grains::LinkedCells, grains::BoxWalls, grains::Gravity,
                                       LeapfrogWithVectorState>
        d(MPI_COMM_WORLD, law(), grains::LinkedCells{}, walls(), gravity(),
          LeapfrogWithVectorState{});
    add_scene(d, grains::test::PaperTriplet{}, 1e-10);
    std::string what;
    try {
      d.initialize();
    } catch (const std::logic_error& e) {
      what = e.what();
    }
    if (what.find("'extra'") == std::string::npos)
      check.fail("a scheme state that cannot travel was not refused by name: '" + what + "'");
  }

  // grains::ImplicitDamping among the policies: with the stiff damping off the run has the bits of
  // the scene without it; with it on, every rank refuses at initialize(), naming it.
  {
    using WithSolve =
        grains::mpi::DistributedSimulation<grains::Sphere, grains::HertzMindlin,
                                           grains::ImplicitDamping, grains::LinkedCells,
                                           grains::BoxWalls, grains::Gravity, Poison>;
    WithSolve off(MPI_COMM_WORLD, law(), grains::ImplicitDamping{}, grains::LinkedCells{}, walls(),
                  gravity(), Poison{});
    Distributed<grains::Sphere> plain = distributed<grains::Sphere>({});
    Serial<grains::Sphere> probe = serial<grains::Sphere>({});
    add_scene(probe, sphere(), 1.0);
    const double step = 0.5 * probe.time_step_limit().max_dt;
    add_scene(off, sphere(), step);
    add_scene(plain, sphere(), step);
    off.run(100);
    plain.run(100);
    check.same_bodies(off.gather_bodies(), plain.gather_bodies(),
                      "the stiff damping's policy, switched off, after step 100");
    grains::HertzMindlin stiff = law();
    stiff.stiff_damping = true;
    stiff.restitution.reset();
    stiff.gamma_n = 1e-6;  // [s]
    WithSolve on(MPI_COMM_WORLD, stiff, grains::ImplicitDamping{}, grains::LinkedCells{}, walls(),
                 gravity(), Poison{});
    add_scene(on, sphere(), step);
    std::string what;
    try {
      on.initialize();
    } catch (const std::logic_error& e) {
      what = e.what();
    }
    if (what.find("stiff_damping") == std::string::npos)
      check.fail("the stiff damping on ranks was not refused by name: '" + what + "'");
  }

  // A NaN force on one body at one step stops every rank with the serial run's message. The body:
  // the one farthest in x from every other at step k, poisoned at step k + 1.
  using S = Serial<grains::Sphere>;
  double dt = 0.0;
  {
    S probe = serial<grains::Sphere>({});
    add_scene(probe, sphere(), 1.0);
    dt = 0.5 * probe.time_step_limit().max_dt;
  }
  constexpr long k = 100;
  S clean = serial<grains::Sphere>({});
  add_scene(clean, sphere(), dt);
  clean.run(k);
  const grains::BodyArrays& b = clean.bodies();
  std::vector<double> xs(b.x.begin(), b.x.end());
  std::sort(xs.begin(), xs.end());
  double lo = 0.0, hi = 0.0, widest = -1.0;
  for (std::size_t i = 1; i + 1 < xs.size(); ++i) {
    const double gap = std::min(xs[i] - xs[i - 1], xs[i + 1] - xs[i]);
    if (gap > widest) widest = gap, lo = xs[i] - 0.5 * gap, hi = xs[i] + 0.5 * gap;
  }
  const Poison poison{lo, hi, k + 1};
  std::string serial_message;
  S bad_ref = serial<grains::Sphere>(poison);
  add_scene(bad_ref, sphere(), dt);
  try {
    bad_ref.run(k + 5);
  } catch (const grains::NonFiniteState& e) {
    serial_message = e.what();
  }
  if (serial_message.empty()) check.fail("the serial run did not stop at the NaN");
  Distributed<grains::Sphere> bad = distributed<grains::Sphere>(poison);
  add_scene(bad, sphere(), dt);
  std::string message;
  try {
    bad.run(k + 5);
  } catch (const grains::mpi::RankFailure& e) {
    message = e.what();
  }
  const std::string tail = message.substr(std::min(message.size(), message.find(": ") + 2));
  if (tail != serial_message)
    check.fail("the NaN's message on this rank: '" + message + "', serial: '" + serial_message +
               "'");

  return world.all_failures(check.failures) == 0 ? 0 : 1;
}
