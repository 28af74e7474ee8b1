#pragma once
// triplet_packing: random packing of Σ2v(2π/3) triplets settling under gravity, the scene of
// C. H. A. Ferraz, "Random packing dynamics of Σ2v(2π/3)-triplets" (docs/scene.md,
// examples/triplet_packing/README.md). One triplet per cubic cell of edge a0 = 2 (b + 2a), centre
// of mass at the cell centre, orientation uniform on SO(3), at rest; gravity -z; six walls.
//
// The scene is one instantiation of grains::Simulation; with ε = 0 the long-range policy is left
// out of the type (not merely set to zero), so such a run pays nothing for it.
//
// Units: SI everywhere, except the command-line ε, which is given in zJ (1e-21 J) because the
// paper's "µJ" cannot be literal (docs/validation.md, "The unit of ε").
//
// The tool's two translation units include this header: main.cpp runs the scene on one process
// (grains::Simulation), mpi_run.cpp, where MPI was found, over the ranks of `mpirun -np R`
// (grains::mpi::DistributedSimulation behind an adapter with the Simulation's members). Its code
// is in an unnamed namespace, as it was when main.cpp held it, so that main.cpp compiles to what
// it did; each unit instantiates only its own scene types.
#include <time.h>
#include <unistd.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <grains/analysis/bond_orientational.hpp>
#include <grains/analysis/coordination.hpp>
#include <grains/analysis/energy_ratio.hpp>
#include <grains/analysis/force_ratios.hpp>
#include <grains/analysis/histogram.hpp>
#include <grains/analysis/packing_fraction.hpp>
#include <grains/analysis/radial_distribution.hpp>
#include <grains/analysis/region.hpp>
#include <grains/boundary/box_walls.hpp>
#include <grains/boundary/gravity.hpp>
#include <grains/boundary/wall_cohesion.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/contact/implicit_damping.hpp>
#include <grains/core/parallel.hpp>
#include <grains/core/time_step_limit.hpp>
#include <grains/engine/scene_checkpoint.hpp>
#include <grains/io/analysis_csv.hpp>
#include <grains/io/checkpoint.hpp>
#include <grains/io/csv.hpp>
#include <grains/io/safe_output.hpp>
#include <grains/io/vtu.hpp>
#include <grains/longrange/coarse_lennard_jones.hpp>
#include <grains/neighbor/linked_cells.hpp>
#include <grains/particle/clump.hpp>
#include <grains/rotation/implicit_quaternion_leapfrog.hpp>
#include <grains/shapes/sigma2v_triplet.hpp>
#include <grains/simulation.hpp>
#include <iostream>
#include <limits>
#include <mutex>
#include <optional>
#include <random>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "../common/command_line.hpp"
#include "run_folder.hpp"
#include "structure.hpp"

namespace fs = std::filesystem;

/// SIGINT / SIGTERM seen: the runs stop after their current piece of steps, checkpointed (one for
/// the program: both translation units read it).
inline volatile std::sig_atomic_t stop_signal = 0;
extern "C" inline void on_stop_signal(int sig) { stop_signal = sig; }

namespace {

constexpr const char* program = "triplet_packing";
constexpr double epsilon_unit = 1e-21;  ///< the command line's ε unit: 1 zJ [J]
constexpr double gravity_g = 9.81;      ///< [m/s^2]
constexpr double young_modulus = 1e8;   ///< Y [Pa] (Table 1)
constexpr double poisson_ratio = 0.3;   ///< (Table 1)
constexpr std::size_t histogram_bins = 50;
constexpr double fastest_triplet_step = 10e-9;  ///< [s] per triplet and step: see max_steps_default
/// An explicit damping step limit this many times below the rest of the scene's marks gamma_n as
/// stiff: refused without --stiff-damping (see run_all).
constexpr double stiff_step_ratio = 100.0;
using packing::effective_radius;  // R_eff of Eq. 9 and the structure measures: structure.hpp
using packing::g6_sphere_cutoff;

/// A bad command line: reported as one line, exit code 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The ranks one run is spread over (mpi_run.cpp), at the few points where they must agree; a run
/// on one process has one rank and leaves the functions empty (each is then the identity).
struct Ranks {
  int rank = 0, size = 1;
  std::function<int(int)> max;                        ///< every rank's value -> the largest
  std::function<double(double)> sum;                  ///< every rank's value -> their sum
  std::function<std::string(std::string)> from_root;  ///< rank 0's text -> on every rank
  /// Every rank's share (share()) of n items of `bytes` bytes each, written into `all` at its
  /// place by its rank, into every rank's `all`.
  std::function<void(char* all, std::size_t n, std::size_t bytes)> gather_shares;
  /// Every rank's strings `mine` (as many on each) -> on rank 0 into `all`, rank r's string k at
  /// all[r mine.size() + k] (rank 0's swapped in, so that both keep their capacity); the other
  /// ranks' `all` is left alone.
  std::function<void(std::span<std::string> mine, std::vector<std::string>& all)> gather_strings;
  /// Rank 0 writes every file and message of the run.
  bool writes() const { return rank == 0; }
  /// [first, last) of the items 0 .. n-1 that rank r computes in map().
  static std::pair<std::size_t, std::size_t> share(std::size_t n, int r, int ranks) {
    const auto at = [&](int q) {  // floor(n q / ranks), without n q's overflow
      const auto m = static_cast<std::size_t>(ranks), k = static_cast<std::size_t>(q);
      return n / m * k + n % m * k / m;
    };
    return {at(r), at(r + 1)};
  }
  /// f(b) for b = 0 .. n-1 in order, each rank computing its share and every rank getting all (T
  /// trivially copyable). Where any rank's share throws, every rank computes them all in order,
  /// so that each throws what one process would, at the same body.
  template <class T, class F>
  std::vector<T> map(std::size_t n, F&& f) const {
    std::vector<T> out(n);
    if (!gather_shares) {
      for (std::size_t b = 0; b < n; ++b) out[b] = f(b);
      return out;
    }
    const auto [first, last] = share(n, rank, size);
    if (any_throws([&] {
          for (std::size_t b = first; b < last; ++b) out[b] = f(b);
        })) {
      for (std::size_t b = 0; b < n; ++b) out[b] = f(b);
      return out;
    }
    gather_shares(reinterpret_cast<char*>(out.data()), n, sizeof(T));
    return out;
  }
  /// part(first, last) of each rank's share of n bodies, added up over the ranks (a
  /// grains::analysis::CoordinationResult: whole counts, exact in doubles below 2^53, so the sum
  /// is the one pass's); on one process part(0, n). Where any rank's share throws, every rank
  /// computes part(0, n), as map() does.
  template <class Part>
  grains::analysis::CoordinationResult add_up(std::size_t n, Part&& part) const {
    if (!sum) return part(0, n);
    const auto [first, last] = share(n, rank, size);
    grains::analysis::CoordinationResult mine;
    if (any_throws([&] { mine = part(first, last); })) return part(0, n);
    const auto total = [&](std::size_t v) {
      return static_cast<std::size_t>(agree_sum(static_cast<double>(v)));
    };
    return grains::analysis::CoordinationResult{} +
           grains::analysis::CoordinationResult{0.0, total(mine.bodies), total(mine.partner_sum),
                                                total(mine.wall_partner_sum)};
  }
  /// f() on every rank (its share of a computation), and whether it threw on any rank: then
  /// each rank computes the whole, so that every rank throws what one process would (the ranks'
  /// data are the same).
  template <class F>
  bool any_throws(F&& f) const {
    int failed = 0;
    try {
      f();
    } catch (const std::exception&) {
      failed = 1;
    }
    return agree_max(failed) != 0;
  }
  int agree_max(int v) const { return max ? max(v) : v; }
  double agree_sum(double v) const { return sum ? sum(v) : v; }
  /// Runs f on rank 0 only (a look at the folder, which the other ranks need not see); what it
  /// throws (a UsageError, a packing::FolderError or another error) is thrown on every rank.
  template <class F>
  void on_root(F&& f) const {
    if (!from_root) return f();
    std::string error;  // its kind ('u', 'f', 'e'), then its message
    if (rank == 0) try {
        f();
      } catch (const UsageError& e) {
        error = std::string("u") + e.what();
      } catch (const packing::FolderError& e) {
        error = std::string("f") + e.what();
      } catch (const std::exception& e) {
        error = std::string("e") + e.what();
      }
    error = from_root(error);
    if (error.empty()) return;
    const std::string what = error.substr(1);
    if (error[0] == 'u') throw UsageError(what);
    if (error[0] == 'f') throw packing::FolderError(what);
    throw std::runtime_error(what);
  }
};
const Ranks one_process{};

/// Whether Sim runs over ranks (mpi_run.cpp's adapter, which names the serial scene it steps).
template <class Sim>
constexpr bool over_ranks = requires {
  typename Sim::serial_type;
};
template <class Sim>
struct SerialOf {
  using type = Sim;
};
template <class Sim>
requires over_ranks<Sim>
struct SerialOf<Sim> {
  using type = typename Sim::serial_type;
};

struct Options {
  std::array<int, 3> cells{4, 4, 8};  ///< triplets per axis (one per cell)
  int threads_per_simulation = 1;     ///< derived from --threads and --realizations
  double epsilon = 0.0;               ///< ε [zJ]
  std::optional<double> gamma_n;      ///< Eq. 5 damping time [s]
  bool unclamped = false;             ///< Eq. 5 as printed (no clamp of F_n at 0)
  bool stiff_damping = false;         ///< gamma_n integrated implicitly
  double stiff_tolerance =
      grains::StiffDampingSolver{}.tolerance;  ///< its solve's stopping residual [1]
  double stiff_relaxation =
      grains::StiffDampingSolver{}.relaxation;  ///< Gauss-Seidel's over-relaxation [1]
  long long stiff_relaxation_from =
      static_cast<long long>(grains::StiffDampingSolver{}.relaxation_from);  ///< sweeps before it
  std::string stiff_solver = "gauss-seidel";  ///< its solve: gauss-seidel, accelerated-gradient,
                                              ///< (multilevel-|gauss-seidel-)conjugate-gradient
  bool stiff_friction_elastic = false;        ///< Eq. 7's limit from the elastic force alone
  std::optional<double> restitution;          ///< e; default 0.5 when neither is given
  double friction = 0.3;                      ///< μ (γt of Eq. 7)
  std::optional<double> dt;         ///< [s]; default: the largest step every policy accepts
  double steps_per_contact = 30.0;  ///< HertzMindlin accuracy knob
  double rayleigh_fraction = 0.5;   ///< HertzMindlin accuracy knob
  std::optional<double> end_time;   ///< [s]
  bool until_relaxed = false;
  double relax_threshold = 1e-4;  ///< K/U below which the bed counts as at rest
  double relax_hold = 2e-4;       ///< for this long [s]
  std::uint64_t seed = 1;
  int realizations = 1;
  fs::path out = "triplet_out";
  std::optional<double> output_interval;    ///< [s] series.csv rows
  std::optional<double> snapshot_interval;  ///< [s] VTU snapshots
  std::optional<int> threads;
  std::optional<double> checkpoint_interval;  ///< [s] between checkpoints (0: at the end only)
  std::optional<fs::path> resume;             ///< continue the run recorded in this folder
  std::optional<double> max_memory_gb;  ///< [GB] refuse scenes estimated larger; default: the RAM
  std::optional<double>
      max_steps;  ///< refuse runs of more steps; default: a week's steps (max_steps_default)
  bool overwrite = false;  ///< remove another run's outputs from --out first
  /// The interval flags left to their defaults (derived from the end time): raised to one step
  /// where the step is longer, never refused.
  bool default_output_interval = false, default_snapshot_interval = false,
       default_checkpoint_interval = false;
  bool paper = false;
  bool quiet = false;
  packing::MeasureFlags measure;  ///< which φ and z the summaries give (both φ are written)
  std::string placement =
      "centre-of-mass";  ///< the point put at each cell centre: centre-of-mass, large-sphere
  std::string orientations = "so3";  ///< so3 (uniform on SO(3)) or euler (uniform Euler angles)
  bool wall_cohesion = false;  ///< Eq. 9 between bodies and the walls too (grains::WallCohesion)
};

constexpr const char* description =
    R"(triplet_packing: random packing of Σ2v(2π/3) triplets (a = 0.1 µm, b = 0.2 µm, d = 0.225 µm,
θ = 2π/3, ρ = 1672.91 kg/m³, Y = 1e8 Pa, ν = 0.3) settling under gravity in a box with six walls,
one triplet per cubic cell of edge 0.8 µm, orientations uniform on SO(3).
SI units unless stated; --flag value or --flag=value.)";

constexpr const char* footer =
    R"(Outputs (docs/outputs.md): series.csv, rdf.csv, g6.csv, g6_spheres.csv, zeta_n.csv, zeta_lj.csv,
final.csv, final_spheres.csv, series.pvd + snapshot_NNNN.vtu, run.txt; with R > 1 also summary.csv
and final_summary.csv (mean and standard error of every final quantity); config.toml (every flag of
the run, defaults resolved: repeat it with --config DIR/config.toml), checkpoint.grains.
A folder holds one run: a second run on it is refused while the first runs (DIR/.lock), and a new
run into a folder holding another run's outputs is refused unless --overwrite.
Exit codes: 2 bad flags or a folder that cannot be used, 1 a failed run, 130 / 143 / 129 stopped by
SIGINT / SIGTERM / SIGHUP (after writing a checkpoint; the message names the --resume command).)";

/// A value for a message (6 significant digits; -1e-9 is not "-0.000000").
std::string num(double x) { return grains::message_number(x, 6); }

/// The flags in `args` read into o, with the defaults that depend on other flags resolved; an exit
/// code when the tool stops here (--help, --version, a bad flag). `given`, if asked for, receives
/// the flags given (on the command line or in a --config file).
std::optional<int> read_flags(const std::vector<std::string>& args, Options& o,
                              std::vector<std::string>* given = nullptr) {
  using namespace grains_tools;
  CommandLine cli(program, description, footer);
  long long seed = 1, realizations = 1, threads = 0;
  const std::string scene = "Scene", contacts = "Contacts (Hertz-Mindlin, Eq. 5, 7, 8)",
                    stepping = "Time stepping", runs = "Runs and output";
  auto* cells =
      cli.numbers(
             "--cells", 3,
             [&o](const std::vector<double>& c) {
               for (std::size_t k = 0; k < 3; ++k) {
                 if (!(c[k] >= 1.0 && c[k] <= 1000.0 && c[k] == std::floor(c[k])))
                   throw CLI::ValidationError(
                       "--cells", "each count must be an integer in [1, 1000], got " + num(c[k]));
                 o.cells[k] = static_cast<int>(c[k]);
               }
             },
             "cells (= triplets) per axis; box = 0.8 µm x cells. default 4,4,8", "NX,NY,NZ")
          ->group(scene);
  cli.flag("--paper", o.paper,
           "the paper's scene: --cells 10,10,30 --end-time 5e-3 (3000 triplets)")
      ->group(scene)
      ->excludes(cells);
  cli.number("--epsilon", o.epsilon,
             "long-range strength ε of Eq. 9 in zJ (1 zJ = 1e-21 J); 0 leaves the long-range "
             "policy out of the "
             "simulation. default 0",
             non_negative())
      ->group(scene);
  auto* restitution =
      cli.number("--restitution", o.restitution,
                 "normal damping as a restitution coefficient in (0, 1]. default 0.5",
                 Bound{[](double e) { return e > 0.0 && e <= 1.0; }, "in (0, 1]"})
          ->group(contacts);
  cli.number("--gamma-n", o.gamma_n,
             "normal damping time γn of Eq. 5 [s] instead (the paper's 5e-4 s is refused as "
             "unstable for any "
             "practical step; see README)",
             non_negative())
      ->group(contacts)
      ->excludes(restitution);
  cli.flag("--stiff-damping", o.stiff_damping,
           "with --gamma-n: its damping integrated implicitly (stable for any gamma_n, the paper's "
           "5e-4 s "
           "included; docs/contacts.md \"Stiff damping\")")
      ->group(contacts);
  cli.number("--stiff-tolerance", o.stiff_tolerance,
             "with --stiff-damping: the solve stops when no contact's impulse would change by more "
             "than this "
             "fraction of the largest impulse. default 1e-8",
             Bound{[](double x) { return x > 0.0 && x < 1.0; }, "in (0, 1)"})
      ->group(contacts);
  cli.number("--stiff-relaxation", o.stiff_relaxation,
             "with --stiff-damping: Gauss-Seidel's over-relaxation factor (1 plain Gauss-Seidel). "
             "default 1.7",
             Bound{[](double x) { return x > 0.0 && x < 2.0; }, "in (0, 2)"})
      ->group(contacts);
  cli.integer("--stiff-relaxation-from", o.stiff_relaxation_from,
              "with --stiff-damping: the plain Gauss-Seidel sweeps each solve makes before "
              "over-relaxing. default 8",
              0, 1000000)
      ->group(contacts);
  cli.text("--stiff-solver", o.stiff_solver,
           "with --stiff-damping: gauss-seidel (projected over-relaxed sweeps, the default), "
           "accelerated-gradient "
           "(the independent check; slower than the default in every scene measured) or "
           "conjugate-gradient "
           "(with --unclamped only: Eq. 5 as printed bounds no impulse) or "
           "multilevel-conjugate-gradient (with --unclamped only: preconditioned by an algebraic "
           "multigrid cycle; fewer iterations, more time in the beds measured) or "
           "gauss-seidel-conjugate-gradient (with --unclamped only: preconditioned by symmetric "
           "Gauss-Seidel; the library's default as printed, the fastest in the beds measured; "
           "docs/contacts.md)",
           "NAME")
      ->check(CLI::IsMember({"gauss-seidel", "accelerated-gradient", "conjugate-gradient",
                             "multilevel-conjugate-gradient", "gauss-seidel-conjugate-gradient"}))
      ->group(contacts);
  cli.flag("--stiff-friction-elastic", o.stiff_friction_elastic,
           "with --stiff-damping: Eq. 7's Coulomb limit from the elastic normal force alone "
           "instead of the paper's "
           "F_n with the last step's damping force (with --unclamped it is the elastic force in "
           "any case)")
      ->group(contacts);
  cli.flag("--unclamped", o.unclamped,
           "with --gamma-n: Eq. 5 as printed, the normal force not clamped at 0 (the damping may "
           "pull)")
      ->group(contacts);
  cli.number("--friction", o.friction, "friction coefficient γt of Eq. 7. default 0.3",
             non_negative())
      ->group(contacts);
  cli.number("--dt", o.dt, "time step [s]. default: the largest step all policies accept",
             positive())
      ->group(stepping);
  cli.number("--steps-per-contact", o.steps_per_contact,
             "dt limit: Hertz contact time / N. default 30", at_least(1.0))
      ->group(stepping);
  cli.number("--rayleigh-fraction", o.rayleigh_fraction, "dt limit: F x Rayleigh time. default 0.5",
             positive())
      ->group(stepping);
  cli.number("--end-time", o.end_time,
             "simulated time [s] (cap with --until-relaxed). default 2e-3 (5e-3 with --paper)",
             positive())
      ->group(stepping);
  cli.flag("--until-relaxed", o.until_relaxed, "stop once K/U < --relax-threshold for --relax-hold")
      ->group(stepping);
  cli.number("--relax-threshold", o.relax_threshold, "default 1e-4", positive())->group(stepping);
  cli.number("--relax-hold", o.relax_hold, "[s] default 2e-4", positive())->group(stepping);
  cli.flag("--wall-cohesion", o.wall_cohesion,
           "with --epsilon: Eq. 9 between each triplet and the walls too, a wall acting as the "
           "triplet's mirror "
           "image (the paper does not say whether walls feel Eq. 9; off by default)")
      ->group(scene);
  cli.text("--placement", o.placement,
           "the point of each triplet put at its cell centre: centre-of-mass (the default) or "
           "large-sphere (the "
           "large sphere's centre; the paper does not say which)",
           "POINT")
      ->check(CLI::IsMember({"centre-of-mass", "large-sphere"}))
      ->group(scene);
  cli.text("--orientations", o.orientations,
           "the initial orientations: so3 (uniform on SO(3), the default) or euler (ZYZ Euler "
           "angles each uniform: "
           "not uniform on SO(3), the body axes crowd the poles; the paper does not say which)",
           "DRAW")
      ->check(CLI::IsMember({"so3", "euler"}))
      ->group(scene);
  cli.integer("--seed", seed, "seed of realization 0; realization k uses (N, k). default 1", 0,
              std::numeric_limits<long long>::max())
      ->group(runs);
  cli.integer("--realizations", realizations,
              "independent realizations (random orientations). default 1", 1, 10000)
      ->group(runs);
  cli.integer("--threads", threads,
              "threads in all (results do not depend on T): min(R, T) realizations run side by "
              "side, each on "
              "T / min(R, T) threads (rounded down), so one realization gets all T. default: the "
              "hardware "
              "threads (OMP_NUM_THREADS if set), one per realization below 1e4 triplets; over "
              "MPI ranks (mpirun -np R): T threads per rank, default 1",
              1, 1024)
      ->group(runs);
  std::string out = o.out.string();
  cli.text("--out", out,
           "output folder (one subfolder per realization when R > 1). default triplet_out", "DIR")
      ->group(runs)
      ->check([](const std::string& v) {
        return v.empty() ? std::string("needs a folder name") : std::string();
      });
  cli.number("--output-interval", o.output_interval,
             "[s] between rows of series.csv. default end-time/400, >= 1e-6", positive())
      ->group(runs);
  cli.number("--snapshot-interval", o.snapshot_interval,
             "[s] between VTU snapshots (0: first and last only). default end-time/10",
             non_negative())
      ->group(runs);
  cli.number("--checkpoint-interval", o.checkpoint_interval,
             "[s] between checkpoints (DIR/checkpoint.grains, written atomically; also at the end "
             "and on "
             "SIGINT/SIGTERM; 0: those only). default end-time/20",
             non_negative())
      ->group(runs);
  std::optional<std::string> resume;
  cli.text("--resume", resume,
           "continue the run recorded in DIR (its flags: DIR/config.toml) from its checkpoint, to "
           "its end time "
           "or a later --end-time; only --end-time, --threads, --max-steps and --quiet may be "
           "given with it. "
           "A folder of several realizations resumes each unfinished one.",
           "DIR")
      ->group(runs);
  cli.number("--max-memory", o.max_memory_gb,
             "[GB] refuse a scene estimated larger (about 4 kB per triplet and realization at a "
             "time). default: "
             "the machine's RAM",
             positive())
      ->group(runs);
  cli.number("--max-steps", o.max_steps,
             "refuse a run of more steps (end-time / dt). default: as many as the scene could run "
             "in a week at the "
             "fastest measured step (10 ns per triplet-step)",
             positive())
      ->group(runs);
  cli.flag("--overwrite", o.overwrite,
           "remove the outputs of an earlier run from --out before starting (without it such a "
           "folder is refused)")
      ->group(runs);
  cli.flag("--quiet", o.quiet, "no progress line on stderr")->group(runs);
  packing::add_measure_flags(cli, o.measure);
  if (auto rc = cli.parse(args)) return rc;
  if (given) *given = cli.given();
  {
    const auto flags = cli.given();
    const auto has = [&](const char* f) {
      return std::find(flags.begin(), flags.end(), f) != flags.end();
    };
    if (!o.stiff_damping &&
        (has("--stiff-tolerance") || has("--stiff-solver") || has("--stiff-relaxation") ||
         has("--stiff-relaxation-from") || o.stiff_friction_elastic))
      throw UsageError(
          "--stiff-tolerance, --stiff-relaxation, --stiff-relaxation-from, --stiff-solver and "
          "--stiff-friction-elastic set --stiff-damping; give --stiff-damping too");
    if (o.wall_cohesion && !(o.epsilon > 0.0))
      throw UsageError(
          "--wall-cohesion applies Eq. 9 between the triplets and the walls; give an --epsilon > 0 "
          "too");
    if (o.stiff_solver.ends_with("conjugate-gradient") && !o.unclamped)
      throw UsageError("--stiff-solver " + o.stiff_solver +
                       " solves Eq. 5 as printed only (no bounds on the impulses); give "
                       "--unclamped too, or use gauss-seidel with the clamp");
    if (o.stiff_solver != "gauss-seidel" &&
        (has("--stiff-relaxation") || has("--stiff-relaxation-from")))
      throw UsageError(
          "--stiff-relaxation and --stiff-relaxation-from set Gauss-Seidel's over-relaxation, "
          "which "
          "--stiff-solver " +
          o.stiff_solver + " does not use; drop them, or use --stiff-solver gauss-seidel");
  }
  o.seed = static_cast<std::uint64_t>(seed);
  o.realizations = static_cast<int>(realizations);
  if (threads > 0) o.threads = static_cast<int>(threads);
  o.out = out;
  if (resume) o.resume = *resume;
  if (o.paper) o.cells = {10, 10, 30};
  if (!o.gamma_n && !o.restitution) o.restitution = 0.5;
  if (!o.end_time) o.end_time = o.paper ? 5e-3 : 2e-3;
  // Measuring φ, z and K/U costs about as much as 1000 steps of the scene, so rows are kept at
  // least 1 µs (about 1000 steps) apart unless asked otherwise.
  o.default_output_interval = !o.output_interval;
  o.default_snapshot_interval = !o.snapshot_interval;
  o.default_checkpoint_interval = !o.checkpoint_interval;
  if (!o.output_interval)
    o.output_interval = std::max(*o.end_time / 400.0, std::min(1e-6, *o.end_time));
  if (!o.snapshot_interval) o.snapshot_interval = *o.end_time / 10.0;
  if (!o.checkpoint_interval) o.checkpoint_interval = *o.end_time / 20.0;
  if (*o.output_interval > *o.end_time)
    throw UsageError("--output-interval exceeds the end time; choose at most " + num(*o.end_time) +
                     " s");
  return std::nullopt;
}

/// The configuration of the run in o, every flag explicit (defaults resolved) and every number
/// with 17 digits, so that `--config` repeats it to the bit and a resumed run keeps its rows and
/// snapshots when it is given a later --end-time.
std::string configuration(const Options& o) {
  using grains_tools::toml_number;
  using grains_tools::toml_string;
  std::vector<std::pair<std::string, std::string>> e{
      {"cells", "[" + std::to_string(o.cells[0]) + ", " + std::to_string(o.cells[1]) + ", " +
                    std::to_string(o.cells[2]) + "]"},
      {"epsilon", toml_number(o.epsilon)},
      {"friction", toml_number(o.friction)},
      {"steps-per-contact", toml_number(o.steps_per_contact)},
      {"rayleigh-fraction", toml_number(o.rayleigh_fraction)},
      {"end-time", toml_number(*o.end_time)},
      {"relax-threshold", toml_number(o.relax_threshold)},
      {"relax-hold", toml_number(o.relax_hold)},
      {"seed", std::to_string(o.seed)},
      {"realizations", std::to_string(o.realizations)},
      {"output-interval", toml_number(*o.output_interval)},
      {"snapshot-interval", toml_number(*o.snapshot_interval)},
      {"checkpoint-interval", toml_number(*o.checkpoint_interval)},
      {"out", toml_string(o.out.string())}};
  if (o.gamma_n) e.emplace_back("gamma-n", toml_number(*o.gamma_n));
  if (o.restitution) e.emplace_back("restitution", toml_number(*o.restitution));
  if (o.dt) e.emplace_back("dt", toml_number(*o.dt));
  if (o.until_relaxed) e.emplace_back("until-relaxed", "true");
  if (o.unclamped) e.emplace_back("unclamped", "true");
  if (o.stiff_damping) e.emplace_back("stiff-damping", "true");
  if (o.stiff_damping) e.emplace_back("stiff-tolerance", toml_number(o.stiff_tolerance));
  if (o.stiff_damping && o.stiff_solver == "gauss-seidel") {
    e.emplace_back("stiff-relaxation", toml_number(o.stiff_relaxation));
    e.emplace_back("stiff-relaxation-from", std::to_string(o.stiff_relaxation_from));
  }
  if (o.stiff_damping) e.emplace_back("stiff-solver", toml_string(o.stiff_solver));
  if (o.stiff_friction_elastic) e.emplace_back("stiff-friction-elastic", "true");
  for (auto& m : packing::measure_config(o.measure)) e.push_back(std::move(m));
  // Written only when not the default, so that a default run's config.toml is what it was.
  if (o.placement != Options{}.placement) e.emplace_back("placement", toml_string(o.placement));
  if (o.orientations != Options{}.orientations)
    e.emplace_back("orientations", toml_string(o.orientations));
  if (o.wall_cohesion) e.emplace_back("wall-cohesion", "true");
  return grains_tools::config_text(program, e);
}

/// What a checkpoint must have been written for to continue this run: the configuration without
/// comments and the entries that may change on resuming (the end time, the folder's path), and
/// the realization.
std::string run_identity(const Options& o, int k) {
  std::istringstream in(configuration(o));
  std::string out, line;
  while (std::getline(in, line))
    if (!line.starts_with("#") && !line.starts_with("end-time = ") && !line.starts_with("out = "))
      out += line + "\n";
  return out + "realization = " + std::to_string(k) + "\n";
}

/// The most steps a run may take unless --max-steps says otherwise: as many as the scene could
/// run in a week at fastest_triplet_step per triplet-step, the fastest step measured (the dilute
/// cloud on one core, docs/performance.md), so that only a run no machine of this kind can finish
/// is refused.
double max_steps_default(std::size_t triplets) {
  return 7.0 * 86400.0 / (double(std::max<std::size_t>(1, triplets)) * fastest_triplet_step);
}

/// The command line into o; with --resume DIR the configuration in DIR/config.toml, with the few
/// flags that may change on resuming from the command line. An exit code when the tool stops here.
std::optional<int> parse_command_line(const std::vector<std::string>& args, Options& o,
                                      const Ranks& ranks) {
  std::vector<std::string> given;
  if (auto rc = read_flags(args, o, &given)) return rc;
  if (!o.resume) return std::nullopt;
  const fs::path dir = *o.resume;
  for (const std::string& flag : given)
    if (flag != "--resume" && flag != "--end-time" && flag != "--threads" && flag != "--quiet" &&
        flag != "--max-steps")
      throw UsageError(
          "--resume continues the run recorded in " + (dir / "config.toml").string() + "; " + flag +
          " cannot change there (only --end-time, --threads, --max-steps and --quiet can)");
  const fs::path file = dir / "config.toml";
  // A run in progress there may not have written config.toml yet: say that it is busy (the lock
  // is taken for real, and held, once the flags are read: run_all).
  // (Over ranks rank 0 alone looks: the lock is the folder's, one process at a time.)
  ranks.on_root([&] {
    if (fs::is_directory(dir)) packing::FolderLock probe(dir);
  });
  if (!fs::exists(file))
    throw UsageError("--resume " + dir.string() +
                     ": no config.toml there (a run writes it with its first checkpoint); "
                     "give the folder of a run (its --out) that wrote a checkpoint, or run it "
                     "again with --overwrite");
  std::vector<std::string> all = args;
  all.insert(all.end(), {"--config", file.string()});
  o = Options{};
  if (auto rc = read_flags(all, o)) return rc;
  o.resume = dir;
  o.out = dir;  // where the run is now, if the folder moved
  return std::nullopt;
}

// ---- the scene
// ------------------------------------------------------------------------------------

using grains::BoxWalls;
using grains::CoarseLennardJones;
using grains::Gravity;
using grains::HertzMindlin;
using grains::ImplicitQuaternionLeapfrog;
using grains::LinkedCells;
using Triplet = grains::Clump<3>;

using grains::ImplicitDamping;  // the stiff damping's solve (--stiff-damping)
using SimDry = grains::Simulation<Triplet, HertzMindlin, ImplicitDamping,
                                  ImplicitQuaternionLeapfrog, LinkedCells, BoxWalls, Gravity>;
using SimCohesive = grains::Simulation<Triplet, HertzMindlin, ImplicitDamping, CoarseLennardJones,
                                       ImplicitQuaternionLeapfrog, LinkedCells, BoxWalls, Gravity>;
using SimCohesiveWalls = grains::Simulation<Triplet, HertzMindlin, ImplicitDamping,
                                            CoarseLennardJones, ImplicitQuaternionLeapfrog,
                                            LinkedCells, BoxWalls, Gravity, grains::WallCohesion>;

constexpr double cell_edge() {
  return 2.0 * (grains::shapes::paper_triplet::b + 2.0 * grains::shapes::paper_triplet::a);
}

grains::analysis::AxisBox container(const Options& o) {
  return {Eigen::Vector3d::Zero(),
          Eigen::Vector3d(o.cells[0] * cell_edge(), o.cells[1] * cell_edge(),
                          o.cells[2] * cell_edge())};
}

HertzMindlin contact_law(const Options& o) {
  HertzMindlin law{
      .young_modulus = young_modulus, .poisson_ratio = poisson_ratio, .friction = o.friction};
  law.gamma_n = o.gamma_n;
  law.restitution = o.restitution;
  law.steps_per_contact = o.steps_per_contact;
  law.rayleigh_fraction = o.rayleigh_fraction;
  law.clamp_normal_force = !o.unclamped;
  law.stiff_damping = o.stiff_damping;
  law.stiff_friction_elastic = o.stiff_friction_elastic;
  return law;
}

grains::StiffDampingSolver stiff_solver(const Options& o) {
  grains::StiffDampingSolver s;
  s.tolerance = o.stiff_tolerance;
  s.relaxation = o.stiff_relaxation;
  s.relaxation_from = static_cast<std::size_t>(o.stiff_relaxation_from);
  using Method = grains::StiffDampingSolver::Method;
  s.method = o.stiff_solver == "accelerated-gradient" ? Method::accelerated_gradient
             : o.stiff_solver == "conjugate-gradient" ? Method::conjugate_gradient
             : o.stiff_solver == "multilevel-conjugate-gradient"
                 ? Method::multilevel_conjugate_gradient
             : o.stiff_solver == "gauss-seidel-conjugate-gradient"
                 ? Method::gauss_seidel_conjugate_gradient
                 : Method::gauss_seidel;
  return s;
}

template <class Sim>
Sim make_simulation(const Options& o) {
  const auto box = container(o);
  const BoxWalls walls{box.lo, box.hi};
  const Gravity gravity{Eigen::Vector3d(0.0, 0.0, -gravity_g)};
  if constexpr (Sim::has_long_range) {
    const CoarseLennardJones lj{.epsilon = o.epsilon * epsilon_unit,
                                .effective_radius = effective_radius};
    if constexpr (std::is_same_v<typename SerialOf<Sim>::type, SimCohesiveWalls>) {
      const grains::WallCohesion wall_lj{
          .potential = lj, .spheres_per_body = 3.0, .lower = box.lo, .upper = box.hi};
      Sim sim{contact_law(o), lj,     ImplicitQuaternionLeapfrog{}, LinkedCells{}, walls,
              gravity,        wall_lj};
      sim.set_stiff_damping_solver(stiff_solver(o));
      return sim;
    } else {
      Sim sim{contact_law(o), lj, ImplicitQuaternionLeapfrog{}, LinkedCells{}, walls, gravity};
      sim.set_stiff_damping_solver(stiff_solver(o));
      return sim;
    }
  } else {
    Sim sim{contact_law(o), ImplicitQuaternionLeapfrog{}, LinkedCells{}, walls, gravity};
    sim.set_stiff_damping_solver(stiff_solver(o));
    return sim;
  }
}

/// Uniform on SO(3): a normalised 4-D standard Gaussian (the density depends on |q| only).
Eigen::Quaterniond random_orientation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  for (;;) {
    Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
    if (q.norm() > 1e-6) return q.normalized();
  }
}

/// ZYZ Euler angles (φ, θ, ψ) each uniform on its range ([0, 2π), [0, π), [0, 2π)): the draw a
/// reader of "random orientations" may have made. Not uniform on SO(3): the body z axis's polar
/// angle is uniform, so its cosine crowds ±1 (E|cos θ| = 2/π instead of 1/2).
Eigen::Quaterniond euler_orientation(std::mt19937_64& rng) {
  constexpr double pi = 3.14159265358979323846;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double phi = 2.0 * pi * u(rng), theta = pi * u(rng), psi = 2.0 * pi * u(rng);
  return Eigen::Quaterniond(Eigen::AngleAxisd(phi, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()));
}

template <class Sim>
void place_triplets(Sim& sim, const Options& o, std::uint64_t realization) {
  const Triplet triplet(grains::shapes::paper_triplet::spheres(),
                        grains::shapes::paper_triplet::density);
  std::seed_seq seq{static_cast<std::uint32_t>(o.seed), static_cast<std::uint32_t>(o.seed >> 32),
                    static_cast<std::uint32_t>(realization)};
  std::mt19937_64 rng(seq);
  const double a0 = cell_edge();
  // --placement large-sphere: the centre of mass sits at the cell centre less the large sphere's
  // body-frame offset, turned by the orientation.
  const auto& body = triplet.body_spheres();
  const auto large = std::max_element(
      body.begin(), body.end(), [](const auto& p, const auto& q) { return p.radius < q.radius; });
  const bool at_large = o.placement == "large-sphere";
  for (int k = 0; k < o.cells[2]; ++k)
    for (int j = 0; j < o.cells[1]; ++j)
      for (int i = 0; i < o.cells[0]; ++i) {
        const Eigen::Quaterniond q =
            o.orientations == "euler" ? euler_orientation(rng) : random_orientation(rng);
        const Eigen::Vector3d centre((i + 0.5) * a0, (j + 0.5) * a0, (k + 0.5) * a0);
        sim.add_particle(triplet, at_large ? Eigen::Vector3d(centre - q * large->center) : centre,
                         q);
      }
}

double round_down_2(double x) {
  const double p = std::pow(10.0, std::floor(std::log10(x)) - 1.0);
  return std::floor(x / p) * p;
}

// ---- measurements
// ---------------------------------------------------------------------------------

struct Sample {
  double t = 0, phi = 0, z = 0, K = 0, U = 0, K_over_U = 0, dissipated = 0;
  double phi_whole_bodies = 0, phi_selected = 0, z_offset_0_05 = 0, z_ratio_1_15 = 0, box_top = 0;
  grains::analysis::LateralGaps gaps;
  double elastic = 0, long_range = 0, long_range_jumps = 0, energy_total = 0;
  double contacts = 0, wall_contacts = 0;
  grains::analysis::AxisBox region;
};

/// The row's measurements at the scene's present state. Over ranks a collective call: the scene
/// gathered to every rank, the bodies' volumes of φ shared out among the ranks (Ranks::map).
template <class Sim>
Sample measure(const Sim& sim, const grains::analysis::AxisBox& box,
               const packing::MeasureOptions& definitions, const Ranks& ranks) {
  Sample s;
  s.t = sim.time();
  try {
    const auto pz = packing::phi_and_z(
        sim.spheres(), sim.bodies(), box, definitions,
        [&](std::size_t n, auto&& volume) {
          return ranks.map<grains::analysis::BodyBoxVolume>(n, volume);
        },
        [&](std::size_t n, auto&& part) { return ranks.add_up(n, part); });
    s.phi = pz.phi;
    s.region = pz.region;
    s.z = pz.z;
    s.phi_whole_bodies = pz.phi_whole_bodies;
    s.phi_selected = pz.phi_selected;
    s.z_offset_0_05 = pz.z_offset_0_05;
    s.z_ratio_1_15 = pz.z_ratio_1_15;
    s.box_top = pz.box_top;
    s.gaps = pz.gaps;
  } catch (const std::invalid_argument&) {
    // A bed too thin for the virtual box (its top layer below the 0.3 µm inset floor, or no centre
    // inside it): no data (docs/outputs.md), and the run goes on. The wall gaps need no box.
    s.phi = s.z = s.phi_whole_bodies = s.phi_selected = s.z_offset_0_05 = s.z_ratio_1_15 =
        s.box_top = std::numeric_limits<double>::quiet_NaN();
    s.region = box.shrunk(packing::phi_wall_inset);
    s.gaps = grains::analysis::lateral_gaps(sim.spheres(), box);
  }
  const auto e = grains::analysis::energies(sim.bodies(), gravity_g, box.lo.z());
  s.K = e.kinetic();
  s.U = e.potential;
  s.K_over_U = e.k_over_u();
  const grains::EnergyReport r = sim.energy();
  s.dissipated = r.dissipated();
  s.elastic = r.elastic;
  s.long_range = r.long_range;
  s.long_range_jumps = r.long_range_jumps;
  s.energy_total = r.total();
  s.contacts = static_cast<double>(sim.contact_count());
  s.wall_contacts = static_cast<double>(sim.wall_contact_count());
  return s;
}

/// Per-body vector sums of the normal contact forces (Eq. 5 with its damping, sphere-sphere and
/// sphere-wall) of the last force evaluation, from the simulation's contact list.
template <class Sim>
std::array<std::vector<double>, 3> normal_force_sums(const Sim& sim) {
  std::array<std::vector<double>, 3> f;
  for (auto& c : f) c.assign(sim.body_count(), 0.0);
  sim.for_each_contact([&](const grains::ContactView& c) {
    const Eigen::Vector3d fn = c.normal_force() * c.normal;
    for (int k = 0; k < 3; ++k) f[k][c.body_i] += fn[k];
    if (!c.wall())
      for (int k = 0; k < 3; ++k) f[k][c.body_j] -= fn[k];
  });
  return f;
}

/// Per-body Eq. 9 forces of the last force evaluation.
template <class Sim>
std::array<std::vector<double>, 3> long_range_force_sums(const Sim& sim) {
  std::array<std::vector<double>, 3> f;
  for (auto& c : f) c.assign(sim.body_count(), 0.0);
  for (std::size_t i = 0; i < sim.body_count(); ++i) {
    const Eigen::Vector3d fi = sim.long_range_force(i);
    for (int k = 0; k < 3; ++k) f[k][i] = fi[k];
  }
  return f;
}

// ---- one realization
// ------------------------------------------------------------------------------

/// Final quantities of one realization (also the columns of final.csv).
struct Final {
  static inline const std::vector<std::string> names{"t_end",
                                                     "phi",
                                                     "z",
                                                     "K_over_U",
                                                     "kinetic",
                                                     "potential",
                                                     "dissipated",
                                                     "contacts",
                                                     "relaxation_time",
                                                     "zeta_n_mean",
                                                     "zeta_n_max",
                                                     "zeta_lj_mean",
                                                     "zeta_lj_max",
                                                     "steps",
                                                     "wall_seconds",
                                                     "ns_per_triplet_step",
                                                     "phi_whole_bodies",
                                                     "z_offset_0.05",
                                                     "z_ratio_1.15",
                                                     "box_top",
                                                     "lateral_gap",
                                                     "lateral_gap_x_lo",
                                                     "lateral_gap_x_hi",
                                                     "lateral_gap_y_lo",
                                                     "lateral_gap_y_hi",
                                                     "phi_selected",
                                                     "cpu_seconds"};
  std::vector<double> values =
      std::vector<double>(names.size(), std::numeric_limits<double>::quiet_NaN());
};

struct Progress {
  std::mutex mutex;
  bool quiet = false;
  int realizations = 1;
  bool alone = true;   ///< one realization at a time: the process's CPU time is its own
  std::string config;  ///< config.toml's text, until written (empty: written, or resuming)
  fs::path config_file;
  const Ranks* ranks = &one_process;
  /// Writes config.toml before a realization's first checkpoint (once for the run).
  void before_checkpoint() {
    std::lock_guard lock(mutex);
    if (config.empty()) return;
    grains::io::write_atomically(config_file, config);
    config.clear();
  }
};

/// Heap per triplet of a packed bed, rounded up (bench_step's bytes_per_triplet: about 3 kB).
constexpr double bytes_per_triplet = 4096.0;
/// The machine's physical memory [bytes] (0 where unknown).
double physical_memory() {
#if defined(_SC_PHYS_PAGES) && defined(_SC_PAGE_SIZE)
  const long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && size > 0 ? double(pages) * double(size) : 0.0;
#else
  return 0.0;
#endif
}

/// CPU time [s] of the calling thread (`thread`) or of the whole process so far.
double cpu_seconds(bool thread) {
  timespec t{};
  ::clock_gettime(thread ? CLOCK_THREAD_CPUTIME_ID : CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

/// A run stopped by a signal (after writing its checkpoint).
struct Interrupted {
  int signal;
};

/// What the run loop keeps besides the simulation, saved in the checkpoint with it.
struct LoopState {
  std::vector<char> identity;  ///< run_identity() of the run the checkpoint belongs to
  std::uintmax_t series_bytes =
      0;                        ///< series.csv up to the last row at a multiple of the row steps
  std::size_t series_step = 0;  ///< the step of that row
  std::uint64_t series_digest = 0;              ///< packing::file_digest of those bytes
  std::vector<double> snapshot_times;           ///< [s] of snapshot_0000.vtu, ... (series.pvd)
  std::vector<std::uint64_t> snapshot_digests;  ///< packing::file_digest of snapshot_0000.vtu, ...
  std::size_t scheduled_snapshots =
      0;                         ///< the snapshots on the schedule (a later one is the end's)
  double next_snapshot = 0.0;    ///< [s]
  double next_checkpoint = 0.0;  ///< [s]
  double below_since = std::numeric_limits<double>::quiet_NaN();  ///< [s]
  double relaxed_at = std::numeric_limits<double>::quiet_NaN();   ///< [s]
  double iterations_sum = 0.0;
  std::size_t iterations_samples = 0, iterations_max = 0, not_converged = 0;
  double wall_before = 0.0;  ///< [s] wall time of the earlier sessions of this run
  double cpu_before = 0.0;   ///< [s] CPU time of the earlier sessions (NaN: not measured)
  template <class Archive>
  void checkpoint(Archive& a) {
    a.state("run_identity", identity);
    a.state("series_bytes", series_bytes);
    a.state("series_step", series_step);
    a.state("series_digest", series_digest);
    a.state("snapshot_times", snapshot_times);
    a.state("snapshot_digests", snapshot_digests);
    a.state("scheduled_snapshots", scheduled_snapshots);
    for (double* v : {&next_snapshot, &next_checkpoint, &below_since, &relaxed_at, &iterations_sum,
                      &wall_before, &cpu_before})
      a.state("loop", *v);
    for (std::size_t* v : {&iterations_samples, &iterations_max, &not_converged})
      a.state("loop", *v);
  }
};

std::string snapshot_name(std::size_t k) {
  char name[64];
  std::snprintf(name, sizeof name, "snapshot_%04zu.vtu", k);
  return name;
}

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? std::numeric_limits<double>::quiet_NaN() : s / double(v.size());
}

/// The scene of realization k, built (not initialised).
template <class Sim>
Sim build_scene(const Options& o, int k) {
  Sim sim = make_simulation<Sim>(o);
  sim.set_threads(o.threads_per_simulation);
  place_triplets(sim, o, static_cast<std::uint64_t>(k));
  return sim;
}

/// Where realization k writes.
fs::path realization_dir(const Options& o, int k) {
  return o.realizations > 1 ? o.out / ("realization_" + std::to_string(k)) : o.out;
}
/// Realization k's checkpoint.
fs::path checkpoint_path(const Options& o, int k) {
  return realization_dir(o, k) / "checkpoint.grains";
}
/// With --resume: whether realization k has a checkpoint to continue from (a run killed before
/// its first checkpoint has none and starts again from its first step).
bool resumes_from_checkpoint(const Options& o, int k) {
  return o.resume && fs::exists(checkpoint_path(o, k));
}

/// Runs realization k on `sim` (its built scene, initialised here unless already; with --resume
/// an empty scene that loads the checkpoint in the run's folder).
template <class Sim>
Final run_realization(const Options& o, int k, double dt, Progress& progress, Sim sim) {
  using clock = std::chrono::steady_clock;
  const fs::path dir = realization_dir(o, k);
  // Over ranks rank 0 writes every file; every rank takes every step of the loop below (its
  // collective calls: the steps, the gathers of measure(), the checkpoints) at the same points.
  const Ranks& ranks = *progress.ranks;
  const bool writer = ranks.writes();
  if (writer) fs::create_directories(dir);
  const auto box = container(o);
  const fs::path checkpoint_file = checkpoint_path(o, k);
  const std::vector<std::string> series_columns{
      "elastic",          "long_range",       "long_range_jumps", "energy_total",
      "contacts",         "wall_contacts",    "phi_whole_bodies", "z_offset_0.05",
      "z_ratio_1.15",     "box_top",          "lateral_gap",      "lateral_gap_x_lo",
      "lateral_gap_x_hi", "lateral_gap_y_lo", "lateral_gap_y_hi"};
  const packing::MeasureOptions definitions = o.measure.options();
  LoopState L;
  const double end_time = *o.end_time;
  const std::size_t total_steps = std::size_t(std::ceil(end_time / dt - 1e-9));
  std::optional<grains::io::SeriesCsv> series;
  std::optional<grains::io::PvdWriter> pvd;
  const auto pvd_entries = [&] {
    std::vector<std::pair<double, std::string>> e;
    for (std::size_t j = 0; j < L.snapshot_times.size(); ++j)
      e.emplace_back(L.snapshot_times[j], snapshot_name(j));
    return e;
  };
  const bool resuming = resumes_from_checkpoint(o, k);
  const std::string identity = run_identity(o, k);
  if (resuming) {
    sim.load_checkpoint(checkpoint_file, [&](auto& a) { L.checkpoint(a); });
    // The checkpoint is this run's, and the files it was written beside are as it left them.
    if (const std::string d =
            packing::first_difference(std::string(L.identity.begin(), L.identity.end()), identity);
        !d.empty())
      throw packing::FolderError(checkpoint_file.string() + " belongs to another run: " + d +
                                 "; resume a checkpoint in the folder of the run that wrote it, or "
                                 "run again with --overwrite");
    const auto changed = [&](const std::string& name) {
      return packing::FolderError(
          name + " in " + dir.string() +
          " was changed since its checkpoint was written beside "
          "it (another run wrote there, or it was edited); the run cannot continue these "
          "files: run it again with --overwrite, or into another --out");
    };
    ranks.on_root([&] {
      if (packing::file_digest(dir / "series.csv", L.series_bytes) != L.series_digest)
        throw changed("series.csv");
      for (std::size_t j = 0; j < L.snapshot_digests.size(); ++j)
        if (packing::file_digest(dir / snapshot_name(j)) != L.snapshot_digests[j])
          throw changed(snapshot_name(j));
    });
    // A snapshot after the schedule's last is the end's: a longer run continues the schedule.
    L.snapshot_times.resize(std::min(L.snapshot_times.size(), L.scheduled_snapshots));
    L.snapshot_digests.resize(L.snapshot_times.size());
    if (sim.time_step() != dt)
      throw std::runtime_error("the checkpoint's time step " + num(sim.time_step()) +
                               " s differs from this run's " + num(dt) + " s");
    // Before anything in the folder is rewritten: a run goes forward only.
    if (sim.step_count() > total_steps)
      throw UsageError("--end-time " + num(end_time) + " s lies before the time the run in " +
                       dir.string() + " has reached (" + grains::message_number(sim.time(), 12) +
                       " s, its checkpoint): a run "
                       "continues forward only; give --end-time " +
                       grains::message_number(sim.time(), 12) +
                       " or later (or run again into a new --out)");
    if (writer) {
      series.emplace(dir / "series.csv", series_columns, L.series_bytes);
      pvd.emplace(dir / "series.pvd", pvd_entries());
    }
  } else {
    sim.set_time_step(dt);
    sim.initialize();
    if (writer) {
      series.emplace(dir / "series.csv", series_columns);
      pvd.emplace(dir / "series.pvd");
    }
    L.next_snapshot =
        *o.snapshot_interval > 0.0 ? *o.snapshot_interval : std::numeric_limits<double>::infinity();
    L.next_checkpoint = *o.checkpoint_interval > 0.0 ? *o.checkpoint_interval
                                                     : std::numeric_limits<double>::infinity();
  }
  // A snapshot's text is composed in pieces, each rank its share of the spheres (over ranks the
  // scene is gathered on every rank), written one after the other by the writer, whose digest is
  // that of the bytes it wrote.
  // The buffers are kept from one snapshot to the next: each is tens of MB in a large scene.
  std::vector<std::string> my_lines(grains::io::vtu_arrays), all_lines;
  std::string tags;
  const auto snapshot = [&] {
    const std::string name = snapshot_name(L.snapshot_times.size());
    const grains::SphereArrays& spheres = sim.spheres();
    const grains::BodyArrays& bodies = sim.bodies();
    grains::io::check_vtu_owners(spheres, bodies);
    const auto [first, last] = Ranks::share(spheres.size(), ranks.rank, ranks.size);
    constexpr std::size_t K = grains::io::vtu_arrays;
    grains::io::vtu_lines(std::span<std::string, K>(my_lines.data(), K), spheres, bodies, first,
                          last);
    if (ranks.gather_strings) ranks.gather_strings(my_lines, all_lines);
    std::uint64_t digest = 0;
    if (writer) {
      const std::vector<std::string_view> pieces = grains::io::vtu_pieces(
          tags, sim.time(), spheres.size(), ranks.gather_strings ? all_lines : my_lines);
      pvd->write_snapshot(sim.time(), name, pieces);
      grains::checkpoint::Checksum sum;
      for (const std::string_view p : pieces) sum.update(p);
      digest = sum.value();
    }
    L.snapshot_times.push_back(sim.time());
    L.snapshot_digests.push_back(digest);
  };
  const auto write_row = [&](const Sample& s) {
    const std::array<double, 15> extra{
        s.elastic,       s.long_range,       s.long_range_jumps, s.energy_total, s.contacts,
        s.wall_contacts, s.phi_whole_bodies, s.z_offset_0_05,    s.z_ratio_1_15, s.box_top,
        s.gaps.min,      s.gaps.x_lo,        s.gaps.x_hi,        s.gaps.y_lo,    s.gaps.y_hi};
    if (writer) series->write({s.t, s.phi, s.z, s.K_over_U, s.K, s.U, s.dissipated}, extra);
  };
  const auto start = clock::now();
  // This realization's CPU time: its thread's when it runs on one thread (its team is the worker
  // thread itself), the process's when it runs alone; else not measured (NaN).
  const bool thread_clock = o.threads_per_simulation == 1;
  const double cpu_start = thread_clock || progress.alone
                               ? cpu_seconds(thread_clock)
                               : std::numeric_limits<double>::quiet_NaN();
  // (over ranks the sum of the ranks' times: collective, at the checkpoints and the end)
  const auto cpu_now = [&] {
    return L.cpu_before + ranks.agree_sum(cpu_seconds(thread_clock) - cpu_start);
  };
  L.identity.assign(identity.begin(), identity.end());
  const auto save = [&] {
    progress.before_checkpoint();
    if (writer) L.series_digest = packing::file_digest(dir / "series.csv", L.series_bytes);
    const double before = L.wall_before, cpu_before = L.cpu_before;
    L.wall_before += std::chrono::duration<double>(clock::now() - start).count();
    L.cpu_before = cpu_now();
    sim.save_checkpoint(checkpoint_file, [&](auto& a) { L.checkpoint(a); });
    L.wall_before = before;
    L.cpu_before = cpu_before;
  };

  const auto steps_per_row =
      std::max<std::size_t>(1, std::size_t(std::llround(*o.output_interval / dt)));
  const double snap_every = *o.snapshot_interval;
  const double checkpoint_every = *o.checkpoint_interval;

  // Rows fall on multiples of steps_per_row, and the run's last step; a checkpoint keeps
  // series.csv up to the last row on a multiple (L.series_bytes), so that a run resumed after its
  // end with a later --end-time writes the rows the longer run would have.
  std::size_t row_step = L.series_step;  // the last row in series.csv
  const auto row = [&](const Sample& sample) {
    write_row(sample);
    row_step = sim.step_count();
    if (row_step % steps_per_row == 0 && writer) {
      L.series_bytes = series->bytes();
      L.series_step = row_step;
    }
  };
  Sample s = measure(sim, box, definitions, ranks);
  if (!resuming) {
    row(s);
    snapshot();
    L.scheduled_snapshots = L.snapshot_times.size();
  }

  // Start of the current run of samples with K/U below the threshold (NaN: none), and the start of
  // the first run that lasted relax_hold: L.below_since, L.relaxed_at.
  auto last_print = start;
  std::size_t steps_at_print = sim.step_count();
  // Steps run between looks at the stop flag (a signal stops the run within this many steps) and
  // at the clock: the progress line comes every 5 s of wall time, however long a row takes.
  constexpr std::size_t piece = 256;
  const auto progress_line = [&] {
    const auto now = clock::now();
    const double since_print = std::chrono::duration<double>(now - last_print).count();
    if (progress.quiet || since_print < 5.0) return;
    // The rate since the last line: a settling bed gets slower as its contacts multiply.
    const double steps_per_s = double(sim.step_count() - steps_at_print) / since_print;
    const double eta = double(total_steps - sim.step_count()) / steps_per_s;
    last_print = now;
    steps_at_print = sim.step_count();
    std::lock_guard lock(progress.mutex);
    std::fprintf(
        stderr,
        "[%s r%d/%d] t = %.4g / %.4g s  %.0f steps/s  ETA %.0f s%s  phi = %.4f  K/U = %.3g\n",
        program, k, progress.realizations, sim.time(), end_time, steps_per_s, eta,
        o.until_relaxed ? " (or earlier, once relaxed)" : "", s.phi, s.K_over_U);
  };
  // A signal seen (over ranks: by any rank, so that all stop at the same step).
  int stop = 0;
  const auto stopped = [&] { return (stop = ranks.agree_max(int(stop_signal))) != 0; };
  // The rotation scheme's fixed-point iterations, sampled at the last step of every output row.
  while (sim.step_count() < total_steps && !(o.until_relaxed && !std::isnan(L.relaxed_at))) {
    // Rows fall on multiples of steps_per_row (so a run resumed mid-row completes that row).
    const std::size_t n =
        std::min(steps_per_row - sim.step_count() % steps_per_row, total_steps - sim.step_count());
    const std::size_t row_end = sim.step_count() + n;
    while (sim.step_count() < row_end && !stopped()) {
      sim.run(std::min(piece, row_end - sim.step_count()));
      progress_line();
    }
    if (sim.step_count() < row_end) {  // stopped by a signal
      save();
      std::ostringstream info;
      info << "interrupted by signal " << stop << " at t = " << sim.time() << " s (step "
           << sim.step_count() << " of " << total_steps << "); checkpoint "
           << checkpoint_file.string() << "\nresume: " << program << " --resume "
           << packing::shell_quoted(o.out.string()) << "\n";
      if (writer) grains::io::write_atomically(dir / "run.txt", info.str());
      throw Interrupted{stop};
    }
    // The run's last step off the row schedule gets its row, and nothing else: the schedules
    // (relaxation, snapshots, checkpoints, the rotation samples) are functions of the scheduled
    // rows alone, so that a later --end-time continues them as the single longer run has them.
    if (sim.step_count() % steps_per_row != 0) {
      row(s = measure(sim, box, definitions, ranks));
      continue;
    }
    {
      const grains::RotationReport& r = sim.last_rotation_report();
      L.iterations_sum += r.mean_iterations;
      ++L.iterations_samples;
      L.iterations_max = std::max(L.iterations_max, r.max_iterations);
      L.not_converged += r.not_converged;
    }
    s = measure(sim, box, definitions, ranks);
    row(s);
    if (s.K_over_U < o.relax_threshold) {
      if (std::isnan(L.below_since)) L.below_since = s.t;
      if (std::isnan(L.relaxed_at) && s.t - L.below_since >= o.relax_hold - 0.5 * dt)
        L.relaxed_at = L.below_since;
    } else {
      L.below_since = std::numeric_limits<double>::quiet_NaN();
    }
    if (sim.time() >= L.next_snapshot - 0.5 * dt) {
      snapshot();
      L.scheduled_snapshots = L.snapshot_times.size();
      while (L.next_snapshot <= sim.time() + 0.5 * dt) L.next_snapshot += snap_every;
    }
    if (sim.time() >= L.next_checkpoint - 0.5 * dt) {
      while (L.next_checkpoint <= sim.time() + 0.5 * dt) L.next_checkpoint += checkpoint_every;
      save();
    }
  }
  const double relaxed_at = L.relaxed_at;
  const double iterations_sum = L.iterations_sum;
  const std::size_t iterations_samples = L.iterations_samples, iterations_max = L.iterations_max,
                    not_converged = L.not_converged;
  if (row_step != sim.step_count())
    row(s = measure(sim, box, definitions, ranks));  // resumed at its end: the last row again
  save();  // the end is a checkpoint too: a later --end-time continues from it
  if (L.snapshot_times.empty() || sim.time() > L.snapshot_times.back()) snapshot();
  const double wall = L.wall_before + std::chrono::duration<double>(clock::now() - start).count();
  const double cpu = cpu_now();

  // Final structure: g(r) and G6 over the bulk (structure.hpp).
  const auto& S = sim.spheres();
  const auto& B = sim.bodies();
  const std::size_t nb = B.size();
  const std::string bulk_note =
      writer ? packing::write_structure(dir, S, B, box, s.region) : std::string();
  const std::span bx(B.x.data(), nb), by(B.y.data(), nb), bz(B.z.data(), nb), bm(B.mass.data(), nb);
  const auto fn = normal_force_sums(sim);
  const auto zeta_n = grains::analysis::force_ratios_in_region(fn[0], fn[1], fn[2], bm, gravity_g,
                                                               bx, by, bz, s.region);
  std::vector<double> zeta_lj(zeta_n.size(), 0.0);
  if constexpr (Sim::has_long_range) {
    const auto fl = long_range_force_sums(sim);
    zeta_lj = grains::analysis::force_ratios_in_region(fl[0], fl[1], fl[2], bm, gravity_g, bx, by,
                                                       bz, s.region);
  }
  if (writer) {
    grains::io::write_histogram(dir / "zeta_n.csv",
                                grains::analysis::histogram_from_zero(zeta_n, histogram_bins));
    grains::io::write_histogram(dir / "zeta_lj.csv",
                                grains::analysis::histogram_from_zero(zeta_lj, histogram_bins));
    grains::io::write_spheres(dir / "final_spheres.csv", S);
  }

  Final f;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double steps = double(sim.step_count());
  f.values = {s.t,
              s.phi,
              s.z,
              s.K_over_U,
              s.K,
              s.U,
              s.dissipated,
              s.contacts,
              relaxed_at,
              mean(zeta_n),
              zeta_n.empty() ? nan : *std::max_element(zeta_n.begin(), zeta_n.end()),
              mean(zeta_lj),
              zeta_lj.empty() ? nan : *std::max_element(zeta_lj.begin(), zeta_lj.end()),
              steps,
              wall,
              wall / (steps * double(nb)) * 1e9,
              s.phi_whole_bodies,
              s.z_offset_0_05,
              s.z_ratio_1_15,
              s.box_top,
              s.gaps.min,
              s.gaps.x_lo,
              s.gaps.x_hi,
              s.gaps.y_lo,
              s.gaps.y_hi,
              s.phi_selected,
              cpu};
  if (writer) {
    grains::io::CsvWriter w(dir / "final.csv", Final::names);
    w.row(f.values);
    w.close();
  }
  if (writer) {
    std::ostringstream info;
    info << "realization " << k << " of " << o.realizations << ", seed (" << o.seed << ", " << k
         << ")\n"
         << "cells " << o.cells[0] << "," << o.cells[1] << "," << o.cells[2] << " (" << nb
         << " triplets), box " << box.hi.x() << " x " << box.hi.y() << " x " << box.hi.z() << " m\n"
         << "epsilon " << o.epsilon << " zJ = " << o.epsilon * epsilon_unit << " J"
         << (Sim::has_long_range ? "" : " (long-range policy not in the simulation)") << "\n"
         << "damping "
         << (o.gamma_n ? "gamma_n = " + grains::message_number(*o.gamma_n, 6) + " s"
                       : "restitution e = " + grains::message_number(*o.restitution, 6))
         << (o.stiff_damping ? ", implicit (stiff damping)" : "")
         << (o.stiff_friction_elastic ? ", Coulomb limit from the elastic force" : "")
         << (o.unclamped ? ", Eq. 5 unclamped" : "") << ", friction " << o.friction << "\n"
         << "dt " << dt << " s, steps " << sim.step_count() << ", end time " << sim.time() << " s\n"
         << "wall time " << wall << " s, " << wall / (steps * double(nb)) * 1e9
         << " ns per triplet-step, CPU time " << cpu << " s\n"
         << "neighbour-list rebuilds " << sim.rebuild_count() << "\n";
    if constexpr (over_ranks<Sim>)
      info << "ranks = " << ranks.size << ", threads per rank = " << o.threads_per_simulation
           << " (grains::mpi::DistributedSimulation; the rebuilds above are rank 0's, the "
              "rotation's iterations are not sampled over ranks)\n";
    else
      info << "rotation fixed point (sampled at the last step of each output row): mean "
           << (iterations_samples ? iterations_sum / double(iterations_samples) : 0.0)
           << " iterations per body, max " << iterations_max << ", bodies not converged "
           << not_converged << "\n";
    if (o.stiff_damping) {
      const grains::StiffDampingReport& r = sim.stiff_damping_report();
      info << "stiff damping solve (" << o.stiff_solver << ", tolerance " << o.stiff_tolerance;
      if (o.stiff_solver == "gauss-seidel")
        info << ", relaxation " << o.stiff_relaxation << " from sweep " << o.stiff_relaxation_from;
      info << "): " << r.solves << " solves, mean " << r.mean_iterations() << " iterations, max "
           << r.max_iterations << "; the last over " << r.last_contacts << " contacts, "
           << r.last_iterations << " iterations, residual " << r.last_residual << "\n";
    }
    info << "relaxed (K/U < " << o.relax_threshold << " for " << o.relax_hold << " s) "
         << (std::isnan(relaxed_at) ? std::string("never")
                                    : "from t = " + grains::message_number(relaxed_at, 6) + " s")
         << "\n"
         << bulk_note << "\n"
         << "G6 points: triplet centres of mass, bonds to centres closer than 2 R_eff = "
         << 2.0 * effective_radius << " m (g6.csv); primary-sphere centres, bonds shorter than "
         << g6_sphere_cutoff << " m (g6_spheres.csv)\n"
         << "zeta_n: |sum of Eq. 5 normal forces (spheres and walls)| / (m g); zeta_lj: |sum of "
            "Eq. 9 "
            "forces| / (m g); bodies in the phi box\n";
    grains::io::write_atomically(dir / "run.txt", info.str());
  }
  return f;
}

/// The step for the scene (realization 0's, which is then run, so no scene is built twice).
template <class Sim>
double choose_time_step(const Options& o, Sim& sim, grains::TimeStepLimit& limit) {
  limit = sim.time_step_limit();
  const double dt = o.dt ? *o.dt : round_down_2(limit.max_dt);
  sim.set_time_step(dt);
  sim.initialize();  // throws grains::UnsafeTimeStep for a step some policy does not accept
  return dt;
}

/// Runs the realizations of o; over ranks (`ranks` from mpi_run.cpp) one realization on --threads
/// T threads per rank (default 1), which mpi_run.cpp has checked.
template <class Sim>
int run_all(Options o, const Ranks& ranks = one_process) {
  const int R = o.realizations;
  const int total = o.threads         ? *o.threads
                    : over_ranks<Sim> ? 1
                                      : grains::parallel::default_threads();
  const int threads = std::max(1, std::min(R, total));  // realizations side by side
  // By default a scene below 1e4 triplets runs each realization on one thread: below that size a
  // second thread gains little (docs/performance.md, "Threads"). --threads T asks for T
  // regardless.
  const std::size_t triplets = std::size_t(o.cells[0]) * o.cells[1] * o.cells[2];
  const int per_simulation = over_ranks<Sim>                  ? total
                             : !o.threads && triplets < 10000 ? 1
                                                              : std::max(1, total / threads);
  if (per_simulation > 1 && !grains::parallel::available) {
    std::fprintf(stderr,
                 "%s: error: --threads %d asks for %d threads per realization, but this build has "
                 "no OpenMP; rebuild with OpenMP or use --threads %d\n",
                 program, total, per_simulation, threads);
    return 2;
  }
  o.threads_per_simulation = per_simulation;
  double dt = 0.0;
  grains::TimeStepLimit limit;
  // Runaway inputs, refused before any work: memory past the machine's (or --max-memory).
  const std::size_t nb = std::size_t(o.cells[0]) * o.cells[1] * o.cells[2];
  {
    const double estimate = double(nb) * bytes_per_triplet * double(threads);
    const double limit_bytes = o.max_memory_gb ? *o.max_memory_gb * 1e9 : physical_memory();
    if (limit_bytes > 0.0 && estimate > limit_bytes) {
      std::fprintf(
          stderr,
          "%s: error: %zu triplets x %d realization(s) at a time need about %.3g GB (%.0f bytes "
          "per triplet), more than the %.3g GB %s; use fewer --cells or raise --max-memory GB\n",
          program, nb, threads, estimate / 1e9, bytes_per_triplet, limit_bytes / 1e9,
          o.max_memory_gb ? "--max-memory allows" : "this machine has");
      return 2;
    }
  }
  std::optional<Sim> first;
  try {
    first.emplace(build_scene<Sim>(o, 0));
    packing::check_contact_offset(o.measure, first->spheres());
    dt = choose_time_step<Sim>(o, *first, limit);
  } catch (const grains::UnsafeTimeStep& e) {
    std::fprintf(stderr,
                 "%s: error: %s\n  (set --dt below the limit, or damp with --restitution)\n",
                 program, e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s: error: %s\n", program, e.what());
    return 2;
  }
  // A stiff gamma_n integrated explicitly: its step limit far below what the rest of the scene
  // allows (the same scene with the damping integrated implicitly), which would take days per
  // microsecond; refused naming the flag that integrates it implicitly.
  if (o.gamma_n && !o.stiff_damping) {
    Options implicit = o;
    implicit.stiff_damping = true;
    const double rest = build_scene<Sim>(implicit, 0).time_step_limit().max_dt;
    if (limit.max_dt * stiff_step_ratio < rest) {
      std::fprintf(stderr,
                   "%s: error: --gamma-n %s s integrated explicitly limits the step to %.3g s "
                   "(%s), %.3g times "
                   "below the %.3g s the rest of the scene allows; give --stiff-damping to "
                   "integrate it implicitly, "
                   "or a --gamma-n below %.3g s\n",
                   program, num(*o.gamma_n).c_str(), limit.max_dt, limit.term.c_str(),
                   rest / limit.max_dt, rest, *o.gamma_n * limit.max_dt * stiff_step_ratio / rest);
      return 2;
    }
  }
  // Step counts that cannot finish, and intervals shorter than a step. A default interval is
  // derived from the end time, so it is raised to one step rather than refused.
  const double steps = std::ceil(*o.end_time / dt);
  if (std::ceil(*o.end_time / dt - 1e-9) < 1.0) {  // (the run loop's step count)
    std::fprintf(
        stderr,
        "%s: error: --end-time %g s is less than one step (dt = %.3g s): the run would take no "
        "step; give an --end-time of at least %.3g s\n",
        program, *o.end_time, dt, dt);
    return 2;
  }
  const double max_steps = o.max_steps ? *o.max_steps : max_steps_default(nb);
  if (!(steps <= max_steps)) {
    std::fprintf(stderr,
                 "%s: error: --end-time %g s at dt = %.3g s%s is %.3g steps, more than %s %.3g "
                 "(%zu triplets at "
                 "10 ns per triplet-step, the fastest measured, would take %.3g days); shorten "
                 "--end-time%s, or "
                 "raise --max-steps\n",
                 program, *o.end_time, dt, o.dt ? " (--dt)" : "", steps,
                 o.max_steps ? "--max-steps" : "the default --max-steps (a week's steps)",
                 max_steps, nb, steps * double(nb) * fastest_triplet_step / 86400.0,
                 o.dt ? ", lengthen --dt" : "");
    return 2;
  }
  for (auto [defaulted, value] :
       {std::pair{o.default_output_interval, &*o.output_interval},
        std::pair{o.default_snapshot_interval, &*o.snapshot_interval},
        std::pair{o.default_checkpoint_interval, &*o.checkpoint_interval}})
    if (defaulted && *value > 0.0 && *value < dt) *value = dt;
  for (const auto& [name, value] : {std::pair{"--output-interval", *o.output_interval},
                                    std::pair{"--snapshot-interval", *o.snapshot_interval},
                                    std::pair{"--checkpoint-interval", *o.checkpoint_interval}})
    if (value > 0.0 && value < dt) {
      std::fprintf(
          stderr,
          "%s: error: %s %g s is shorter than the time step %.3g s; give at least one step "
          "(or 0 where it turns the output off)\n",
          program, name, value, dt);
      return 2;
    }
  // The folder is this run's for its whole life; a new run does not mix with an old one's files.
  std::optional<packing::FolderLock> lock;
  try {
    ranks.on_root([&] {
      lock.emplace(o.out);
      if (!o.resume) packing::claim_for_new_run(o.out, o.overwrite);
    });
  } catch (const packing::FolderError& e) {
    std::fprintf(stderr, "%s: error: %s\n", program, e.what());
    return 2;
  }
  std::fprintf(stderr,
               "%s: %zu triplets (%d x %d x %d cells), epsilon = %g zJ (%g J)%s, %s, friction %g, "
               "dt = %.3g s, end time %.3g s%s, %d realization(s), %d at a time on %d thread(s) "
               "each -> %s\n",
               program, nb, o.cells[0], o.cells[1], o.cells[2], o.epsilon, o.epsilon * epsilon_unit,
               Sim::has_long_range ? "" : " (no long-range policy)",
               o.gamma_n ? ("gamma_n = " + grains::message_number(*o.gamma_n, 6) + " s").c_str()
                         : ("restitution " + grains::message_number(*o.restitution, 6)).c_str(),
               o.friction, dt, *o.end_time, o.until_relaxed ? " (or until relaxed)" : "", R,
               threads, per_simulation, o.out.string().c_str());
  if (ranks.size > 1 || over_ranks<Sim>)
    std::fprintf(stderr, "%s: one realization over %d MPI rank(s), %d thread(s) each\n", program,
                 ranks.size, per_simulation);
  std::fprintf(
      stderr, "%s: largest accepted step %.3g s, set by the %s (%s); %.3g steps to the end time\n",
      program, limit.max_dt, limit.term.c_str(), limit.detail.c_str(), std::ceil(*o.end_time / dt));
  if (!o.paper && o.cells == Options{}.cells)
    std::fprintf(
        stderr,
        "%s: default scene, shrunk from the paper's 10 x 10 x 30 cells (3000 triplets) "
        "and 5 ms to 4 x 4 x 8 cells (128 triplets, a bed about 1 µm deep) and %g ms; --paper "
        "runs the full scene\n",
        program, *o.end_time * 1e3);

  Progress progress;
  progress.quiet = o.quiet;
  progress.realizations = R;
  progress.alone = threads == 1;
  progress.ranks = &ranks;
  // The run's flags, for --config and --resume, written with the first checkpoint (so a folder
  // with a config.toml always holds a checkpoint of that run, or its first steps to redo).
  if (!o.resume && ranks.writes()) progress.config = configuration(o);
  progress.config_file = o.out / "config.toml";
  std::vector<Final> finals(R);
  std::vector<std::string> errors(R);
  std::atomic<int> next{0}, interrupted{0};
  std::atomic<bool> usage_error{false};  // a flag the checkpoint contradicts (exit 2)
  auto worker = [&] {
    for (int k = next++; k < R && !interrupted; k = next++) {
      try {
        // With --resume an empty scene loads the checkpoint (run_realization).
        const bool has_checkpoint = resumes_from_checkpoint(o, k);
        Sim scene = has_checkpoint ? make_simulation<Sim>(o)
                    : k == 0       ? std::move(*first)
                                   : build_scene<Sim>(o, k);
        if (has_checkpoint) scene.set_threads(o.threads_per_simulation);
        finals[k] = run_realization<Sim>(o, k, dt, progress, std::move(scene));
      } catch (const Interrupted& i) {
        interrupted = i.signal;
        errors[k] = "stopped by signal " + std::to_string(i.signal);
      } catch (const UsageError& e) {
        usage_error = true;
        errors[k] = e.what();
      } catch (const packing::FolderError& e) {
        usage_error = true;
        errors[k] = e.what();
      } catch (const grains::NonFiniteState& e) {
        // The step that failed is half done; the last checkpoint is left as it was, the last good
        // state on disk.
        const fs::path cp = checkpoint_path(o, k);
        errors[k] = std::string(e.what()) +
                    (fs::exists(cp)
                         ? "; " + cp.string() + " keeps the state of the last checkpoint before it"
                         : std::string("; no checkpoint was written before it"));
      } catch (const std::exception& e) {
        errors[k] = e.what();
      }
    }
  };
  // The main thread is one of the workers, so that with one realization the OpenMP team that
  // built the scene also runs it (a second team would hold idle threads: more threads than
  // cores makes libgomp stop spinning, and every parallel region then waits on the kernel).
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (interrupted) {
    std::fprintf(stderr,
                 "%s: stopped by %s; checkpoint written in %s; continue with: %s --resume %s\n",
                 program,
                 interrupted == SIGINT    ? "SIGINT"
                 : interrupted == SIGTERM ? "SIGTERM"
                 : interrupted == SIGHUP  ? "SIGHUP"
                                          : "a signal",
                 o.out.string().c_str(), program, packing::shell_quoted(o.out.string()).c_str());
    return 128 + interrupted;
  }
  if (usage_error) {
    for (int k = 0; k < R; ++k)
      if (!errors[k].empty())
        std::fprintf(stderr, "%s: %s (see --help)\n", program, errors[k].c_str());
    return 2;
  }
  int failed = 0;
  for (int k = 0; k < R; ++k)
    if (!errors[k].empty()) {
      std::fprintf(stderr, "%s: realization %d failed: %s\n", program, k, errors[k].c_str());
      ++failed;
    }
  if (failed) return 1;

  // Mean and standard error over realizations of every final quantity.
  const std::size_t nq = Final::names.size();
  std::vector<double> m(nq, 0.0), se(nq, std::numeric_limits<double>::quiet_NaN());
  for (std::size_t q = 0; q < nq; ++q) {
    double sum = 0.0;
    for (const auto& f : finals) sum += f.values[q];
    m[q] = sum / R;
    if (R > 1) {
      double ss = 0.0;
      for (const auto& f : finals) ss += (f.values[q] - m[q]) * (f.values[q] - m[q]);
      se[q] = std::sqrt(ss / (R - 1) / R);
    }
  }
  if (ranks.writes()) {
    std::vector<std::string> header;
    std::vector<double> values;
    for (std::size_t q = 0; q < nq; ++q) {
      header.push_back(Final::names[q] + "_mean");
      header.push_back(Final::names[q] + "_err");
      values.push_back(m[q]);
      values.push_back(se[q]);
    }
    header.push_back("realizations");
    values.push_back(double(R));
    grains::io::CsvWriter w(o.out / "final_summary.csv", header);
    w.row(values);
    w.close();
  }
  const auto idx = [&](const std::string& name) {
    return std::size_t(std::find(Final::names.begin(), Final::names.end(), name) -
                       Final::names.begin());
  };
  // summary.csv: the φ that --phi-definition names.
  const grains::io::SummaryRow row{o.epsilon,   m[idx("phi_selected")], se[idx("phi_selected")],
                                   m[idx("z")], se[idx("z")],           double(R)};
  if (ranks.writes()) grains::io::write_summary(o.out / "summary.csv", std::span(&row, 1));

  // One realization has values, not a mean with an error: printed as such (no "+- nan").
  std::printf("# triplet_packing: %zu triplets, epsilon = %g zJ, %d realization(s)%s\n", nb,
              o.epsilon, R, R > 1 ? "; mean +- standard error" : "");
  for (std::size_t q = 0; q < nq; ++q)
    if (R > 1)
      std::printf("%-20s %.6g +- %.2g\n", Final::names[q].c_str(), m[q], se[q]);
    else
      std::printf("%-20s %.6g\n", Final::names[q].c_str(), m[q]);
  return 0;
}

/// Whether `file` is a checkpoint of a run over ranks (grains::mpi::DistributedSimulation's
/// format, docs/mpi.md "Checkpoints"): its first record names that class. A file that cannot be
/// read is not (the run that loads it names what is wrong).
bool written_over_ranks(const fs::path& file) {
  try {
    const std::vector<char> payload = grains::checkpoint::read_file(file);
    grains::checkpoint::Loader l(payload, "'" + file.string() + "'");
    l.section("grains::mpi::DistributedSimulation");
    return true;
  } catch (const grains::CheckpointError&) {
    return false;
  }
}

/// The tool on one process or over ranks: the flags read (an exit code where they stop it),
/// the stop signals caught, then run(o) (its exit code; an error escaping it is exit code 1).
template <class Run>
int tool_main(int argc, char** argv, Run&& run, const Ranks& ranks = one_process) {
  Options o;
  try {
    if (auto rc = parse_command_line(std::vector<std::string>(argv + 1, argv + argc), o, ranks))
      return *rc;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "%s: %s (see --help)\n", program, e.what());
    return 2;
  } catch (const packing::FolderError& e) {
    std::fprintf(stderr, "%s: error: %s\n", program, e.what());
    return 2;
  }
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  std::signal(SIGHUP,
              on_stop_signal);  // a closed terminal stops the run as SIGTERM does, checkpointed
  try {
    return run(o);
  } catch (const UsageError& e) {  // a folder the chosen path cannot continue (main.cpp)
    std::fprintf(stderr, "%s: %s (see --help)\n", program, e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", program, e.what());
    return 1;
  }
}

}  // namespace
