#pragma once
// grains::mpi::DistributedSimulation<Particle, Policies...>: one DEM scene stepped over the ranks
// of an MPI communicator, with the same bits on any rank count as grains::Simulation with the same
// policies (docs/mpi.md, "The distributed step"). Whole bodies are owned by the rank of their
// tile (mpi/decomposition.hpp), the bodies within the ghost width of a rank's tiles are its ghosts
// (mpi/body_exchange.hpp), and each rank holds its owned bodies and ghosts in the serial run's
// stored order: a body's global id is its place in that order, and a rank's bodies are sorted by
// it. The contact pass then lists, tests and sums each owned body's contacts in the serial order
// (each pair across a rank boundary is evaluated on both ranks; no force travels back). Per step:
// the kicks and the drift of the owned bodies, one vote (all_vote: rebuild, failure, largest first
// impact), one ghost update (the 16 moving doubles of each ghost), at a rebuild the migration of
// bodies and of the contact histories they take part in (keyed by the global sphere pair) and a
// new ghost exchange, then the forces. At each rebuild the ranks' cuts of the tile curve follow
// the work (set_balance): a change of the cuts moves bodies between ranks and changes no bit. Needs
// MPI (link grains::mpi); every call that steps or gathers is collective over the communicator, and
// every rank adds the same particles.
//
// What it takes (refused at compile time, naming why): a contact law with a neighbour search;
// isotropic particles (the isotropic path) or a rotation scheme that turns slices of the scene
// (its per-body state travels with migrating bodies); one material; a long-range potential over
// the neighbour search's body list. grains::ImplicitDamping may be among the policies, but the
// stiff damping itself is refused at initialize(): its global solve is not decomposed yet. Each
// rank runs its passes on a team of set_threads() threads with the serial engine's schedule
// (engine/step_schedule.hpp): the bits do not depend on the thread count either. MPI is called
// from the calling thread only, between the teams (MPI_THREAD_FUNNELED).
#include <mpi.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <grains/core/aligned_vector.hpp>
#include <grains/core/share_plan.hpp>
#include <grains/engine/scene_checkpoint.hpp>
#include <grains/engine/scene_state.hpp>
#include <grains/io/checkpoint.hpp>
#include <grains/mpi/body_exchange.hpp>
#include <grains/mpi/check.hpp>
#include <grains/mpi/decomposition.hpp>
#include <grains/mpi/exact_sum.hpp>
#include <grains/mpi/step_vote.hpp>
#include <grains/passes/contact_pass.hpp>
#include <grains/passes/rotation_pass.hpp>
#include <grains/rotation/isotropic.hpp>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <typeinfo>
#include <utility>
#include <vector>

namespace grains::mpi {

/// A live contact as gather_contacts() reports it: two spheres (a < b) or a sphere and a wall,
/// numbered as the serial Simulation stores them (docs/mpi.md), and its history.
template <class History>
struct ContactRecord {
  static constexpr std::uint64_t wall_flag = std::uint64_t{1} << 63;
  std::uint64_t a = 0;  ///< sphere a, or wall_flag | plane index for a wall contact
  std::uint64_t b = 0;  ///< sphere b (> a), or the sphere touching the wall
  History history{};
  bool wall() const noexcept { return (a & wall_flag) != 0; }
};

/// One rank's share of the work and of the messages, as DistributedSimulation::rank_report()
/// gives it (now, or for the step: what each step sends).
struct RankReport {
  std::size_t owned = 0;                ///< bodies this rank owns
  std::size_t ghosts = 0;               ///< other ranks' bodies it keeps
  std::size_t listed_pairs = 0;         ///< sphere pairs of its list (each with an owned body)
  std::size_t touching = 0;             ///< of those, touching at the last evaluation
  std::size_t long_range_pairs = 0;     ///< body pairs of its long-range list
  std::size_t neighbours = 0;           ///< ranks it exchanges ghosts with
  std::size_t messages_per_step = 0;    ///< point-to-point messages it sends per step (ghosts)
  std::size_t bytes_per_step = 0;       ///< bytes of those [B]
  std::size_t reductions_per_step = 1;  ///< collective reductions per step (the vote)
  /// CPU time of its steps' own work since initialize() (kicks, drift, forces: not the vote, the
  /// ghosts' messages or the rebuilds), on all its threads, estimated from one step in
  /// DistributedSimulation::timing_interval [s]
  double compute_seconds = 0.0;
};

/// How DistributedSimulation's cuts of the tile curve follow the work (docs/mpi.md, "Balance").
/// At initialize() every mode cuts by body count; at each neighbour-list rebuild after it:
enum class Balance {
  fixed,     ///< the cuts of initialize() for the whole run
  model,     ///< each tile weighs its bodies' passes and pairs (the thread shares' weights)
  measured,  ///< the model's weights, each rank's scaled to its measured compute time (default)
};

namespace detail {
/// An archive (engine/checkpoint_declarations.hpp's protocol) that keeps pointers to a policy's
/// state arrays of doubles, and the names of its states that are arrays of another kind.
struct DoubleArrays {
  std::vector<AlignedVector<double>*> out;
  std::vector<std::string> other;  ///< array states that are not AlignedVector<double>
  void section(std::string_view) {}
  template <class T>
  void param(std::string_view, const T&, const char* = nullptr) {}
  template <class T>
  void state(std::string_view name, T& v) {
    if constexpr (std::is_same_v<T, AlignedVector<double>>)
      out.push_back(&v);
    else if constexpr (requires {
                         v.size();
                         v.data();
                       })
      other.emplace_back(name);
  }
};
/// An archive that passes a policy's parameters and sections on to `inner` (a checkpoint's
/// Saver or Loader: compared on load) and keeps its state out: DistributedSimulation writes the
/// state that does not depend on the decomposition itself. The neighbour search's state (its
/// lists, rebuilt at a resume) is left out; the rotation scheme's per-body arrays of doubles are
/// written by the simulation (counted here); any other state is named in `refused`.
template <class Inner>
struct PolicyParams {
  enum class Kind { lists, rotation, other };
  Inner& inner;
  Kind kind = Kind::other;
  std::size_t rotation_arrays = 0;  ///< AlignedVector<double> states of the rotation scheme
  std::string refused;              ///< the first state that cannot be written
  void section(std::string_view name) { inner.section(name); }
  template <class T>
  void param(std::string_view name, const T& v, const char* advice = nullptr) {
    inner.param(name, v, advice);
  }
  template <class T>
  void state(std::string_view name, T&) {
    if (kind == Kind::lists) return;
    if constexpr (std::is_same_v<T, AlignedVector<double>>)
      if (kind == Kind::rotation) {
        ++rotation_arrays;
        return;
      }
    if (refused.empty()) refused = std::string(name);
  }
};
}  // namespace detail

template <ParticleShape Particle, class... Policies>
class DistributedSimulation : grains::detail::SceneState<Particle, Policies...> {
  using Base = grains::detail::SceneState<Particle, Policies...>;
  using roles = typename Base::roles;
  using History = typename roles::History;
  using Schedule = typename Base::Schedule;
  using Base::law, Base::neighbors, Base::lr_, Base::dt, Base::guard,
      Base::checked_speed_or_estimate, Base::check_setup, Base::check_first_impacts,
      Base::pair_of_bodies, Base::wall_pair, Base::boundary, Base::expected_speed,
      Base::validate_policies, Base::user_body, Base::add_fields, Base::rotation, Base::start_walls;
  using Base::policies_, Base::bodies_, Base::spheres_, Base::contact_, Base::walls_,
      Base::settings_, Base::schedule_, Base::order_, Base::extent_, Base::material_, Base::time_,
      Base::step_count_, Base::rebuilds_, Base::stamp_, Base::initialized_;
  static constexpr std::size_t spb = Base::spheres_per_body;
  static constexpr bool has_boundary = Base::has_boundary;
  static constexpr std::size_t history_doubles = sizeof(History) / sizeof(double);
  static_assert(Base::has_contact_law && Base::has_neighbor_search,
                "grains::mpi::DistributedSimulation: the scene needs a contact law and a "
                "neighbour search (grains::LinkedCells): ranks exchange the bodies within the "
                "contacts' reach");
  static constexpr bool has_long_range = Base::has_long_range;
  static_assert(!has_long_range || roles::has_body_list,
                "grains::mpi::DistributedSimulation: a long-range potential needs the neighbour "
                "search's body list (grains::LinkedCells has one)");
  static constexpr bool turns = Base::has_rotation_integrator;
  static_assert(!turns || roles::turns_by_share,
                "grains::mpi::DistributedSimulation: this rotation scheme turns the whole scene at "
                "once (it does not accept slices), so a rank cannot turn its own bodies; use a "
                "scheme with accepts_slices (grains::ImplicitQuaternionLeapfrog, the default)");
  static_assert(!Base::has_materials,
                "grains::mpi::DistributedSimulation: one material only (grains::Materials' "
                "per-body material does not travel with migrating bodies yet)");
  static_assert(sizeof(History) % sizeof(double) == 0,
                "grains::mpi::DistributedSimulation: a contact history travels as doubles");

 public:
  using particle_type = Particle;
  using Record = ContactRecord<History>;
  /// Steps between the cheap run-time checks (as grains::Simulation::check_interval).
  static constexpr std::size_t check_interval = 64;
  /// Steps per timed step of the compute (rank_report().compute_seconds, the measured balance).
  static constexpr std::size_t timing_interval = 64;

  explicit DistributedSimulation(MPI_Comm comm, Policies... policies)
      : Base(std::move(policies)...), comm_(comm) {
    validate_policies();
    schedule_.set_threads(1, "grains::mpi::DistributedSimulation");
    grains::mpi::detail::check(MPI_Comm_rank(comm_, &rank_), who, "MPI_Comm_rank");
    grains::mpi::detail::check(MPI_Comm_size(comm_, &ranks_), who, "MPI_Comm_size");
  }

  /// As grains::Simulation::add_particle; every rank adds every particle, in the same order.
  std::size_t add_particle(const Particle& shape, const Eigen::Vector3d& position,
                           const Eigen::Quaterniond& orientation = Eigen::Quaterniond::Identity(),
                           const Eigen::Vector3d& velocity = Eigen::Vector3d::Zero(),
                           const Eigen::Vector3d& omega_world = Eigen::Vector3d::Zero()) {
    if (initialized_)
      throw std::logic_error(std::string(who) +
                             "::add_particle: particles must be added before initialize()");
    const std::size_t b = bodies_.size();
    grains::detail::check_particle(shape, b, position, orientation, velocity, omega_world);
    grains::detail::store_body(bodies_, shape, b, position, orientation.normalized(), velocity,
                               omega_world);
    grains::detail::store_spheres(spheres_, extent_, shape, b);
    order_.added(static_cast<std::uint32_t>(b));
    return b;
  }
  /// As grains::Simulation's setters.
  void set_time_step(double step) {
    if (!(step > 0.0) || !std::isfinite(step))
      throw std::invalid_argument(std::string(who) +
                                  "::set_time_step: dt must be positive and finite, got " +
                                  message_number(step));
    settings_.time_step = step;
  }
  void set_expected_impact_speed(double v) {
    if (!(v >= 0.0) || !std::isfinite(v))
      throw std::invalid_argument(std::string(who) +
                                  "::set_expected_impact_speed: the speed must be finite and >= 0 "
                                  "[m/s], got " +
                                  message_number(v));
    settings_.expected_impact_speed = v;
  }
  void accept_initial_overlaps(bool accept) { settings_.accept_initial_overlaps = accept; }
  /// How the cuts follow the work from the next rebuild on (any time; the same on every rank).
  /// No mode changes a bit of the run: only which rank computes what.
  void set_balance(Balance b) noexcept { balance_ = b; }
  Balance balance() const noexcept { return balance_; }
  /// The cuts move only where the new ones make the costliest rank's work smaller by more than
  /// this fraction of the new costliest (default 0.05; 0: wherever they differ).
  void set_balance_tolerance(double fraction) {
    if (!(fraction >= 0.0) || !std::isfinite(fraction))
      throw std::invalid_argument(std::string(who) +
                                  "::set_balance_tolerance: the fraction must be finite and >= 0, "
                                  "got " +
                                  message_number(fraction));
    balance_tolerance_ = fraction;
  }
  void set_body_order(BodyOrder order) {
    if (initialized_)
      throw std::logic_error(std::string(who) + "::set_body_order: call it before initialize()");
    settings_.body_order = order;
  }
  /// Threads each rank's passes run on (default 1; 0: OpenMP's default, OMP_NUM_THREADS), as
  /// grains::Simulation::set_threads: the kicks, turns and drift of the owned bodies, their
  /// contact and long-range pieces and their gathers on one team, each thread on its share
  /// (docs/mpi.md, "Threads per rank"). The messages stay on the calling thread, between the
  /// teams: more than one thread needs MPI started at MPI_THREAD_FUNNELED or above
  /// (MPI_Init_thread) and this call made on the thread that started it; otherwise, and without
  /// OpenMP, more than one is refused. The bits do not depend on the count (nor on the ranks').
  void set_threads(int threads) {
    constexpr const char* where = "grains::mpi::DistributedSimulation::set_threads";
    const int t = parallel::resolve_threads(threads, where);
    if (t > 1) require_funneled(t, where);
    schedule_.set_threads(t, where);
  }
  /// The thread count in use on this rank.
  int threads() const noexcept { return schedule_.threads(); }
  /// As grains::Simulation::set_min_bodies_per_thread (a rank's bodies: owned and ghosts).
  void set_min_bodies_per_thread(std::size_t bodies) {
    if (bodies == 0)
      throw std::invalid_argument(std::string(who) +
                                  "::set_min_bodies_per_thread: the count must be >= 1");
    schedule_.set_min_bodies_per_thread(bodies);
  }

  /// The largest safe step, as grains::Simulation::time_step_limit, before initialize() (every
  /// rank holds the whole scene then: the same limit on every rank).
  TimeStepLimit time_step_limit() const {
    if (initialized_)
      throw std::logic_error(std::string(who) +
                             "::time_step_limit: ask before initialize() (the ranks hold parts "
                             "of the scene after it)");
    return guard().limit(checked_speed_or_estimate());
  }

  /// Checks the whole scene as grains::Simulation::initialize does (every rank holds it, so every
  /// rank refuses alike), sorts it into the serial stored order, cuts the tiles among the ranks,
  /// sends each body to its rank and computes the forces at t0. Collective.
  void initialize() {
    if (initialized_) return;
    check_setup();
    // grains::ImplicitDamping may be among the policies (a program that chooses the stiff mode at
    // run time); its solve may not run.
    if constexpr (Base::implicit_damping_possible)
      if (grains::detail::prepared_kernel(law()).implicit_damping())
        throw std::logic_error(std::string(who) +
                               "::initialize: the contact law's damping is implicit "
                               "(HertzMindlin::stiff_damping), whose solve is one system over all "
                               "contacts and is not decomposed over ranks yet; run the stiff "
                               "damping with grains::Simulation, or switch it off");
    contact_.set_checked_speed(expected_speed());
    guard().refuse_unsafe(dt(), checked_speed_or_estimate());
    if (settings_.body_order == BodyOrder::space_filling && order_.identity())
      order_.sort(bodies_, spheres_, material_);
    place_spheres(0, bodies_.size());
    if constexpr (turns) grains::detail::update_world_omega(bodies_, 0, bodies_.size());
    contact_.prepare_kernel(law());
    start_walls();
    list_threads();
    neighbors().rebuild(spheres_, 0.0);
    if constexpr (has_long_range) neighbors().rebuild_bodies(bodies_, cutoff());  // its skin
    grains::detail::check_initial_overlaps(
        neighbors().pairs(), spheres_, settings_.accept_initial_overlaps,
        [this](std::uint32_t s) { return user_body(spheres_.owner[s]); },
        [this](std::uint32_t s) { return order_.user_sphere(s); });
    total_ = bodies_.size();
    make_layout();
    redistribute(all_on_rank_0(), true);
    guarded([&] {
      bodies_.clear_forces();
      add_fields(true, 0, bodies_.size());
      forces(false);  // outside a team: each pass on threads of its own
    });
    // V(t0) over all ranks (collective; a rank that failed adds what it has: its failure stops
    // the run at the next vote).
    if constexpr (has_long_range) lr_.set_initial_energy(all_sum(lr_.energy_sum(), comm_).value());
    if constexpr (turns) start_rotation();
    initialized_ = true;
    ++stamp_;
  }

  /// One step of kick-drift-kick, as grains::Simulation::step, over the ranks. Collective. A
  /// failure on any rank (a non-finite state, a body too fast, an unsafe step) is thrown on every
  /// rank as RankFailure with the lowest failing rank's message, at the vote of this step (a
  /// failure in the first half) or of the next (one in the second half; run() and the gathers
  /// vote once more at their end).
  void step() {
    if (!initialized_) initialize();
    if (failed_)
      throw std::logic_error(std::string(who) + "::step: a rank failed; the run stopped");
    const double h = 0.5 * dt();
    bool stale = false;
    int team = 0;  // this step's team (0: to start, after a rebuild changed the bodies)
    // The compute is timed on one step in timing_interval, which stands for them all: a CPU clock
    // is a system call, dear beside a small rank's step. Only the cuts read it, never a result.
    const bool timed = step_count_ % timing_interval == 0;
    const double t0 = timed ? cpu_seconds() : 0.0;
    if (error_.empty())
      guarded([&] {
        team = start_team();
        stale = first_half(h, team);
        // The long-range work of the force before the evaluation (as the Simulation's, at its
        // kicked velocities; before a rebuild restarts the pass).
        if constexpr (has_long_range)
          if (error_.empty()) add_long_range_work();
      });
    const double first = timed ? cpu_seconds() - t0 : 0.0;
    // The messages, on this thread between the teams (MPI_THREAD_FUNNELED).
    const StepOutcome outcome = vote(stale);
    check_first_impacts(outcome.max_impact_speed);  // the same speed on every rank
    update_ghosts();
    if (outcome.rebuild) {
      redistribute(owned_now(), false);
      team = 0;
    }
    const double t1 = timed ? cpu_seconds() : 0.0;
    if (error_.empty())
      guarded([&] {
        if (team == 0) team = start_team();
        // The forces, the long-range work of the force after them, the second half kick.
        schedule_.run_team(team, [&] {
          if (forces(true)) second_half(h);
        });
        if (schedule_.any_flag(Schedule::kicked_flag)) fail_non_finite();
      });
    if (timed) compute_ += static_cast<double>(timing_interval) * (first + (cpu_seconds() - t1));
    time_ += dt();
    ++step_count_;
    ++stamp_;
    if (step_count_ % check_interval == 0 && error_.empty()) guarded([&] { run_checks(); });
  }
  void run(std::size_t steps) {
    for (std::size_t n = 0; n < steps; ++n) step();
    settle();
  }
  /// A vote without a step: a failure still pending (the last step's second half) is thrown on
  /// every rank. Collective.
  void settle() {
    if (!initialized_) initialize();
    check_first_impacts(vote(false).max_impact_speed);  // the step's check, not dropped
  }

  double time() const noexcept { return time_; }  ///< [s]
  double time_step() const noexcept { return dt(); }
  std::size_t step_count() const noexcept { return step_count_; }
  std::size_t rebuild_count() const noexcept { return rebuilds_; }
  std::size_t body_count() const noexcept { return total_; }  ///< on all ranks
  std::size_t owned_count() const noexcept { return owned_block_.size(); }
  std::size_t ghost_count() const noexcept { return ghost_block_.size(); }
  /// Bodies that came to this rank from another at the rebuilds so far (after the first).
  std::size_t arrived_count() const noexcept { return arrived_; }
  /// Rebuilds at which the cuts moved (set_balance).
  std::size_t recut_count() const noexcept { return recuts_; }
  /// This rank's bodies, ghosts, pairs and messages now (not collective).
  RankReport rank_report() const {
    RankReport r;
    r.owned = owned_block_.size();
    r.ghosts = ghost_block_.size();
    r.listed_pairs = pairs_.size();
    for (std::size_t p = 0; p < contact_.active.size() && p < pairs_.size(); ++p)
      r.touching += contact_.active[p];
    r.long_range_pairs = lr_pairs_.size();
    if (exchange_) {
      r.neighbours = exchange_->neighbours().size();
      r.messages_per_step = r.neighbours;
      r.bytes_per_step = exchange_->bodies_sent() * GhostExchange::moving_fields * sizeof(double);
    }
    r.compute_seconds = compute_;
    return r;
  }
  const RankLayout& layout() const { return *layout_; }
  int rank() const noexcept { return rank_; }
  int ranks() const noexcept { return ranks_; }

  /// The energies now, as grains::Simulation::energy gives them, to the bit, on every rank: each
  /// an exact sum of the terms of the bodies, contacts, pairs and steps (each term counted on one
  /// rank: a body's by its owner, a contact's and a long-range pair's by the owner of its body i
  /// or sphere i, a wall contact's by its body's), the ranks' sums merged by all_sum. Collective
  /// (a vote first, then one exchange of the sums).
  EnergyReport energy() {
    static_assert(fields_sum_exactly,
                  "grains::mpi::DistributedSimulation::energy: every field must add its potential "
                  "energy as terms per body (ExactFieldEnergy: add_potential_energy(bodies, sum, "
                  "first, last), as grains::Gravity does), so that its sum does not depend on "
                  "which rank holds which body");
    settle();
    enum { translation, turning, field, elastic, damping, friction, potential_now, work, count };
    std::vector<ExactSum> sums(count);
    sums[damping] = contact_.damping;
    for (const auto& [b, e] : owned_runs_) {
      grains::detail::add_kinetic(sums[translation], sums[turning], bodies_, b, e);
      Base::add_field_energies(sums[field], b, e);
      grains::detail::add_contact_energies(sums[elastic], sums[damping], sums[friction], bodies_, b,
                                           e);
    }
    if constexpr (has_long_range) {
      sums[potential_now] = lr_.energy_sum();
      sums[work] = lr_.work_sum();
    }
    const std::vector<ExactSum> all = all_sum(std::span<const ExactSum>(sums), comm_);
    EnergyReport r;
    r.kinetic_translation = all[translation].value();
    r.kinetic_rotation = all[turning].value();
    r.field_potential = all[field].value();
    r.elastic = all[elastic].value();
    r.dissipated_damping = all[damping].value();
    r.dissipated_friction = all[friction].value();
    if constexpr (has_long_range) {
      r.long_range = all[potential_now].value();
      r.long_range_jumps = lr_.jumps(r.long_range, all[work].value());
    }
    return r;
  }

  /// Every body's state, in add_particle() order, on every rank. Collective (with a vote first).
  BodyArrays gather_bodies() {
    settle();
    const std::size_t w = 1 + BodyArrays::array_names.size();
    const std::vector<double> all = all_gather(pack_owned(false), "gather_bodies");
    BodyArrays out;
    out.resize(total_);
    auto arrays = out.arrays();
    for (std::size_t r = 0; r < all.size() / w; ++r) {
      const double* rec = all.data() + r * w;
      const std::size_t u =
          user_body(static_cast<std::uint32_t>(std::bit_cast<std::uint64_t>(rec[0])));
      for (std::size_t a = 0; a < arrays.size(); ++a) (*arrays[a])[u] = rec[1 + a];
    }
    return out;
  }
  /// Every live contact of the last force evaluation with its history, sorted by (a, b), on every
  /// rank; a sphere pair is reported by the owner of sphere a's body. Collective (a vote first).
  std::vector<Record> gather_contacts() {
    settle();
    std::vector<double> mine;
    live_contacts(
        [&](std::uint64_t a, std::uint64_t b, const History& h, std::uint32_t I, std::uint32_t) {
          if (owned_[I]) append_record(mine, a, b, h);
        });
    const std::vector<double> all = all_gather(mine, "gather_contacts");
    std::vector<Record> out = read_records(all);
    sort_records(out);
    return out;
  }

  /// Every primary sphere as grains::Simulation::spheres() gives it (add_particle() numbering:
  /// body b's at b * spheres_per_body ..., owner the body's add_particle() index), on every rank.
  /// Collective (a vote first).
  SphereArrays gather_spheres() {
    settle();
    const std::vector<double> all = all_gather(pack_spheres(), "gather_spheres");
    constexpr std::size_t w = 1 + 7 * spb;
    SphereArrays out;
    out.resize(total_ * spb);
    auto arrays = out.double_arrays();
    for (std::size_t r = 0; r < all.size() / w; ++r) {
      const double* rec = all.data() + r * w;
      const std::uint32_t u =
          user_body(static_cast<std::uint32_t>(std::bit_cast<std::uint64_t>(rec[0])));
      for (std::size_t m = 0; m < spb; ++m) {
        const std::size_t s = std::size_t{u} * spb + m;
        for (std::size_t a = 0; a < arrays.size(); ++a) (*arrays[a])[s] = rec[1 + m * 7 + a];
        out.owner[s] = u;
      }
    }
    return out;
  }
  /// Calls visit(const ContactView&) for every contact of the last force evaluation, as
  /// grains::Simulation::for_each_contact does and in its order (sphere pairs by their stored
  /// spheres, then the walls plane by plane, spheres ascending), with the serial run's bits and
  /// its numbering, on every rank: each rank's contacts of its owned bodies (a pair by the owner
  /// of sphere i's body) gathered to all. Collective (a vote first).
  template <class Visit>
  void for_each_contact(Visit&& visit) {
    settle();
    constexpr std::size_t w = 12;  // a, b, normal, point, overlap, force
    std::vector<double> mine;
    const auto global_sphere = [&](std::uint32_t s) { return gid_[s / spb] * spb + s % spb; };
    const auto put = [&](std::uint64_t a, std::uint64_t b, const auto& g,
                         const Eigen::Vector3d& f) {
      mine.push_back(std::bit_cast<double>(a));
      mine.push_back(std::bit_cast<double>(b));
      for (int k = 0; k < 3; ++k) mine.push_back(g.normal[k]);
      for (int k = 0; k < 3; ++k) mine.push_back(g.point[k]);
      mine.push_back(g.overlap);
      for (int k = 0; k < 3; ++k) mine.push_back(f[k]);
    };
    contact_.for_each(
        pairs_, spheres_,
        [&](std::uint32_t i, std::uint32_t j, const auto& g, const Eigen::Vector3d& f) {
          if (owned_[spheres_.owner[i]]) put(global_sphere(i), global_sphere(j), g, f);
        });
    if constexpr (has_boundary)
      walls_.for_each(
          spheres_, [&](std::uint32_t s, std::uint32_t k, const auto& g, const Eigen::Vector3d& f) {
            if (owned_[spheres_.owner[s]]) put(Record::wall_flag | k, global_sphere(s), g, f);
          });
    const std::vector<double> all = all_gather(mine, "for_each_contact");
    std::vector<std::size_t> at(all.size() / w);
    for (std::size_t r = 0; r < at.size(); ++r) at[r] = r * w;
    const auto key = [&](std::size_t r, int k) {
      return std::bit_cast<std::uint64_t>(all[r + static_cast<std::size_t>(k)]);
    };
    std::sort(at.begin(), at.end(), [&](std::size_t x, std::size_t y) {
      return key(x, 0) < key(y, 0) || (key(x, 0) == key(y, 0) && key(x, 1) < key(y, 1));
    });
    const auto stored_body = [](std::uint64_t s) { return static_cast<std::uint32_t>(s / spb); };
    for (const std::size_t r : at) {
      const double* d = all.data() + r;
      const std::uint64_t a = key(r, 0), b = key(r, 1);
      const bool wall = (a & Record::wall_flag) != 0;
      const auto sb = static_cast<std::uint32_t>(b);
      ContactView c{
          wall ? user_body(stored_body(b)) : user_body(stored_body(a)),
          wall ? ContactView::no_body : user_body(stored_body(b)),
          wall ? order_.user_sphere(sb) : order_.user_sphere(static_cast<std::uint32_t>(a)),
          wall ? static_cast<std::uint32_t>(a & ~Record::wall_flag) : order_.user_sphere(sb),
          Eigen::Vector3d(d[2], d[3], d[4]),
          Eigen::Vector3d(d[5], d[6], d[7]),
          d[8],
          Eigen::Vector3d(d[9], d[10], d[11])};
      visit(static_cast<const ContactView&>(c));
    }
  }
  /// The sphere-sphere and sphere-wall contacts of the last force evaluation, as
  /// grains::Simulation::contact_count() and wall_contact_count() give them, on every rank (an
  /// integer sum: the same on any rank count). Collective (a vote first).
  std::pair<std::size_t, std::size_t> contact_counts() {
    settle();
    std::uint64_t n[2] = {0, 0};
    for (std::size_t k = 0; k < contact_.contacts; ++k)
      n[0] += owned_[spheres_.owner[pairs_[contact_.touching[k]].i]];
    if constexpr (has_boundary)
      walls_.for_each_live_key([&](std::uint32_t, std::uint32_t s, const History&) {
        n[1] += owned_[spheres_.owner[s]];
      });
    grains::mpi::detail::check(MPI_Allreduce(MPI_IN_PLACE, n, 2, MPI_UINT64_T, MPI_SUM, comm_), who,
                               "MPI_Allreduce");
    return {static_cast<std::size_t>(n[0]), static_cast<std::size_t>(n[1])};
  }
  /// The long-range force on every body at the last force evaluation [N] (world frame), in
  /// add_particle() order, as grains::Simulation::long_range_force gives it, on every rank.
  /// Collective (a vote first).
  std::vector<Eigen::Vector3d> gather_long_range_forces() requires has_long_range {
    settle();
    std::vector<double> mine;
    for (std::size_t l = 0; l < bodies_.size(); ++l)
      if (owned_[l]) {
        mine.push_back(std::bit_cast<double>(gid_[l]));
        const Eigen::Vector3d f = lr_.force(l);
        for (int k = 0; k < 3; ++k) mine.push_back(f[k]);
      }
    const std::vector<double> all = all_gather(mine, "gather_long_range_forces");
    std::vector<Eigen::Vector3d> out(total_, Eigen::Vector3d::Zero());
    for (std::size_t r = 0; r + 4 <= all.size(); r += 4)
      out[user_body(static_cast<std::uint32_t>(std::bit_cast<std::uint64_t>(all[r])))] = {
          all[r + 1], all[r + 2], all[r + 3]};
    return out;
  }

  /// Writes the whole state to `file` (a std::filesystem::path or a string naming one), from rank
  /// 0, atomically, in the checkpoint file format of docs/checkpoint.md with this class's records
  /// (docs/mpi.md, "Checkpoints"): every body and sphere in the serial stored order, the rotation
  /// scheme's per-body state, every live contact and its history by global sphere pair, the
  /// energies as exact sums, every policy's parameters. Nothing in it depends on the rank count:
  /// the file is byte-identical for any. Collective (a vote first); a file that cannot be
  /// written is a CheckpointError on every rank.
  template <class File>
  void checkpoint(const File& file) {
    write_checkpoint(file, static_cast<NoCallerFields*>(nullptr));
  }
  /// The same with extra(archive) on rank 0: fields of the caller's own after the scene's (a
  /// program's loop state), as grains::Simulation::save_checkpoint's extra; the same function
  /// given to resume(file, extra) reads them back.
  template <class File, class Extra>
  void checkpoint(const File& file, Extra&& extra) {
    write_checkpoint(file, &extra);
  }

  /// Replaces this scene by the one `file` holds (written by checkpoint() on any rank count) and
  /// distributes it over this communicator's ranks: stepping on gives the bits of the run that
  /// wrote it, had it never stopped, on any rank count. Call it, on every rank, instead of adding
  /// particles and initialize(), on a DistributedSimulation built with the same policy types and
  /// parameters. Rank 0 reads the file and sends it to all. A file from another scene type, with
  /// other parameters, another format version, cut off or corrupted is refused on every rank
  /// (CheckpointError, naming the first difference) before anything changes. Collective.
  template <class File>
  void resume(const File& file) {
    read_checkpoint(file, static_cast<NoCallerFields*>(nullptr));
  }
  /// The same with extra(archive) on every rank: the caller's fields that checkpoint(file, extra)
  /// wrote (extra may have run when the file is refused after it).
  template <class File, class Extra>
  void resume(const File& file, Extra&& extra) {
    read_checkpoint(file, &extra);
  }

 private:
  struct NoCallerFields {};
  template <class File, class Extra>
  void write_checkpoint(const File& file, Extra* extra) {
    if (!initialized_)
      throw std::logic_error(std::string(who) + "::checkpoint: call it after initialize()");
    settle();
    constexpr const char* where = "grains::mpi::DistributedSimulation::checkpoint";
    const std::size_t nr = state_.size(), width = record_width();
    const std::vector<double> all = gather_root(pack_owned(true), where);
    std::vector<double> contacts;
    live_contacts(
        [&](std::uint64_t a, std::uint64_t b, const History& h, std::uint32_t I, std::uint32_t) {
          if (owned_[I]) append_record(contacts, a, b, h);
        });
    const std::vector<double> all_contacts = gather_root(contacts, where);
    std::vector<ExactSum> sums{contact_.damping, {}, {}};
    if constexpr (has_long_range) {
      sums[1] = lr_.energy_sum();
      sums[2] = lr_.work_sum();
    }
    const std::vector<ExactSum> total = all_sum(std::span<const ExactSum>(sums), comm_);
    std::string error;
    if (rank_ == 0) try {
        Whole w;
        w.settings = settings_;
        w.time = time_;
        w.step_count = step_count_;
        w.extent = extent_;
        w.order = order_;
        w.checked_speed = contact_.checked_speed;
        w.rotation_index = state_index_;
        const std::size_t n = total_;
        w.bodies.resize(n);
        for (auto* v : {&w.bx, &w.by, &w.bz, &w.radius}) v->resize(n * spb);
        w.rotation.assign(nr, std::vector<double>(n));
        if constexpr (has_long_range)
          for (auto* v : {&w.lr_fx, &w.lr_fy, &w.lr_fz}) v->resize(n);
        auto arrays = w.bodies.arrays();
        for (std::size_t r = 0; r < all.size() / width; ++r) {
          const double* rec = all.data() + r * width;
          const auto g = static_cast<std::size_t>(std::bit_cast<std::uint64_t>(rec[0]));
          const double* at = rec + 1;
          for (auto* a : arrays) (*a)[g] = *at++;
          for (std::size_t m = 0; m < spb; ++m)
            for (auto* v : {&w.bx, &w.by, &w.bz, &w.radius}) (*v)[g * spb + m] = *at++;
          for (std::size_t a = 0; a < nr; ++a) w.rotation[a][g] = *at++;
          if constexpr (has_long_range)
            for (auto* v : {&w.lr_fx, &w.lr_fy, &w.lr_fz}) (*v)[g] = *at++;
        }
        std::vector<Record> records = read_records(all_contacts);
        sort_records(records);
        for (const Record& c : records) {
          w.contact_a.push_back(c.a);
          w.contact_b.push_back(c.b);
          w.contact_history.push_back(c.history);
        }
        w.damping = total[0].canonical();
        if constexpr (has_long_range) {
          w.lr_energy = total[1].value();
          w.lr_work = total[2].canonical();
          w.lr_energy0 = lr_.initial_energy();
        }
        const grains::checkpoint::Saver saver =
            grains::checkpoint::save_all([&](grains::checkpoint::Saver& a) {
              whole_fields(a, w);
              if constexpr (!std::is_same_v<Extra, NoCallerFields>) {
                a.section("caller");
                (*extra)(a);
              }
            });
        grains::checkpoint::write_file(std::filesystem::path(file), saver.payload());
      } catch (const std::exception& e) {
        error = e.what();
      }
    share_error(error);
  }

  template <class File, class Extra>
  void read_checkpoint(const File& file, Extra* extra) {
    if (initialized_ || bodies_.size() != 0)
      throw std::logic_error(std::string(who) +
                             "::resume: call it on a DistributedSimulation that has no particles "
                             "and has not stepped (the checkpoint holds the whole scene)");
    constexpr const char* where = "grains::mpi::DistributedSimulation::resume";
    const std::filesystem::path path(file);
    std::vector<char> payload;
    std::string error;
    if (rank_ == 0) try {
        payload = grains::checkpoint::read_file(path);
      } catch (const std::exception& e) {
        error = e.what();
      }
    share_error(error);
    std::uint64_t size = payload.size();
    grains::mpi::detail::check(MPI_Bcast(&size, 1, MPI_UINT64_T, 0, comm_), where, "MPI_Bcast");
    payload.resize(static_cast<std::size_t>(size));
    for (std::uint64_t at = 0; at < size;) {  // in pieces an int can count
      const std::uint64_t piece = std::min<std::uint64_t>(size - at, 1u << 30);
      grains::mpi::detail::check(
          MPI_Bcast(payload.data() + at, static_cast<int>(piece), MPI_CHAR, 0, comm_), where,
          "MPI_Bcast");
      at += piece;
    }
    // Every rank reads the same bytes: every rank refuses alike, before anything changes.
    Whole w;
    {
      grains::checkpoint::Loader l(payload, "'" + path.string() + "'");
      whole_fields(l, w);
      if constexpr (!std::is_same_v<Extra, NoCallerFields>) {
        l.section("caller");
        (*extra)(l);
      }
      if (!l.finished())
        l.fail("holds more than this scene type saves: it was written by another scene type");
      const std::size_t n = w.bodies.size();
      bool consistent = w.contact_b.size() == w.contact_a.size() &&
                        w.contact_history.size() == w.contact_a.size();
      for (const auto* a : w.bodies.arrays()) consistent &= a->size() == n;
      for (const auto* v : {&w.bx, &w.by, &w.bz, &w.radius}) consistent &= v->size() == n * spb;
      for (const auto& v : w.rotation) consistent &= v.size() == n;
      if constexpr (has_long_range)
        for (const auto* v : {&w.lr_fx, &w.lr_fy, &w.lr_fz}) consistent &= v->size() == n;
      for (std::size_t c = 0; c < w.contact_a.size() && consistent; ++c) {
        const bool wall = (w.contact_a[c] & Record::wall_flag) != 0;
        consistent = w.contact_b[c] < n * spb && (wall || w.contact_a[c] < w.contact_b[c]);
      }
      if (!consistent)
        l.fail("is inconsistent (its arrays or contacts disagree in size): it is corrupted");
    }
    settings_ = w.settings;
    time_ = w.time;
    step_count_ = w.step_count;
    extent_ = w.extent;
    order_ = std::move(w.order);
    order_.loaded();
    total_ = w.bodies.size();
    bodies_ = std::move(w.bodies);
    spheres_.resize(total_ * spb);
    for (std::size_t sp = 0; sp < total_ * spb; ++sp) {
      spheres_.bx[sp] = w.bx[sp];
      spheres_.by[sp] = w.by[sp];
      spheres_.bz[sp] = w.bz[sp];
      spheres_.radius[sp] = w.radius[sp];
      spheres_.owner[sp] = static_cast<std::uint32_t>(sp / spb);
    }
    contact_.set_checked_speed(w.checked_speed);
    place_spheres(0, total_);
    contact_.prepare_kernel(law());
    // The walls' planes without initialize()'s overlap check: the bodies may touch them now.
    if constexpr (has_boundary) walls_.set_planes(boundary().planes());
    neighbors().rebuild(spheres_, 0.0);  // the skin, for the ghost width
    if constexpr (has_long_range) neighbors().rebuild_bodies(bodies_, cutoff());
    make_layout();
    if constexpr (turns) {
      // The scheme's per-body arrays, as the file names them (its initialize() is not run: the
      // state is the saved one).
      grains::mpi::detail::DoubleArrays c;
      rotation().checkpoint(c);
      state_.clear();
      state_index_ = w.rotation_index;
      for (std::size_t k = 0; k < state_index_.size(); ++k) {
        if (state_index_[k] >= c.out.size())
          throw CheckpointError("grains: checkpoint '" + path.string() +
                                "' names a rotation state this scheme does not have");
        AlignedVector<double>* v = c.out[state_index_[k]];
        v->assign(w.rotation[k].begin(), w.rotation[k].end());
        state_.push_back(v);
      }
    }
    std::vector<Record> carried(w.contact_a.size());
    for (std::size_t c = 0; c < carried.size(); ++c)
      carried[c] = {w.contact_a[c], w.contact_b[c], w.contact_history[c]};
    redistribute(all_on_rank_0(), true, &carried);
    // The energies so far are rank 0's share (each rank adds its own from here on); the forces of
    // the last evaluation, for the next step's long-range work.
    if (rank_ == 0) {
      contact_.damping = ExactSum::from_terms(w.damping);
    }
    if constexpr (has_long_range) {
      for (std::size_t l = 0; l < bodies_.size(); ++l) {
        const auto g = static_cast<std::size_t>(gid_[l]);
        lr_.set_force(l, w.lr_fx[g], w.lr_fy[g], w.lr_fz[g]);
      }
      lr_.set_initial_energy(w.lr_energy0);
      if (rank_ == 0)
        lr_.restore_sums(ExactSum::from_terms(std::span<const double>(&w.lr_energy, 1)),
                         ExactSum::from_terms(w.lr_work));
    }
    initialized_ = true;
    ++stamp_;
    settle();  // a failure of a rank's part (a contact whose bodies it lacks) stops all
  }

  static constexpr const char* who = "grains::mpi::DistributedSimulation";

  /// More than one thread: MPI gives MPI_THREAD_FUNNELED or more (the messages are sent by the
  /// thread that calls step(), while the teams' other threads make no MPI call), and this is
  /// that thread; else `where` refuses, naming the level and how to get it.
  static void require_funneled(int threads, const char* where) {
    int provided = MPI_THREAD_SINGLE, main = 0;
    grains::mpi::detail::check(MPI_Query_thread(&provided), where, "MPI_Query_thread");
    if (provided < MPI_THREAD_FUNNELED)
      throw std::invalid_argument(
          std::string(where) + ": " + std::to_string(threads) +
          " threads per rank need MPI's thread level MPI_THREAD_FUNNELED (the messages stay on "
          "the thread that started MPI), but MPI was started at " +
          (provided == MPI_THREAD_SINGLE ? "MPI_THREAD_SINGLE" : std::to_string(provided)) +
          "; start it with MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided), or ask "
          "for 1 thread");
    grains::mpi::detail::check(MPI_Is_thread_main(&main), where, "MPI_Is_thread_main");
    if (!main)
      throw std::invalid_argument(std::string(where) + ": " + std::to_string(threads) +
                                  " threads per rank need the calls (this one and the steps) "
                                  "on the thread that started MPI (MPI_THREAD_FUNNELED); call "
                                  "them there, or ask for 1 thread");
  }
  /// The neighbour search builds its lists on this rank's threads (they do not depend on it).
  void list_threads() {
    if constexpr (ThreadedNeighborSearch<typename roles::neighbor_type>)
      neighbors().set_threads(schedule_.threads());
  }

  /// The state a checkpoint holds, in the serial stored order (nothing in it depends on the
  /// decomposition).
  struct Whole {
    RunSettings settings;
    double time = 0.0;  ///< [s]
    std::size_t step_count = 0;
    grains::detail::SceneExtent extent;
    grains::detail::UserOrder<spb> order;
    BodyArrays bodies;                                ///< [stored body]
    std::vector<double> bx, by, bz, radius;           ///< [stored sphere] body frame [m]
    std::vector<std::uint32_t> rotation_index;        ///< which of the scheme's arrays, in order
    std::vector<std::vector<double>> rotation;        ///< [array][stored body]
    double checked_speed = 0.0;                       ///< [m/s]
    std::vector<std::uint64_t> contact_a, contact_b;  ///< as Record, sorted by (a, b)
    std::vector<History> contact_history;
    std::vector<double> damping;  ///< the stiff damping's work, the exact sum's canonical list [J]
    std::vector<double> lr_fx, lr_fy, lr_fz;   ///< [stored body] long-range force [N]
    double lr_energy = 0.0, lr_energy0 = 0.0;  ///< [J]
    std::vector<double> lr_work;               ///< canonical list [J]
  };
  /// The checkpoint's records, named once for saving and loading (docs/mpi.md, "Checkpoints").
  template <class Archive>
  void whole_fields(Archive& a, Whole& w) {
    a.section(who);
    grains::detail::checkpoint_scene_type<DistributedSimulation>(a);
    a.state("time_step", w.settings.time_step);
    a.state("time", w.time);
    a.state("step_count", w.step_count);
    a.state("expected_speed", w.settings.expected_impact_speed);
    a.state("body_order", w.settings.body_order);
    a.state("accept_overlaps", w.settings.accept_initial_overlaps);
    w.extent.checkpoint(a);
    for (std::size_t k = 0; k < BodyArrays::array_names.size(); ++k)
      a.state(BodyArrays::array_names[k], *w.bodies.arrays()[k]);
    const std::pair<const char*, std::vector<double>*> spheres[] = {
        {"bx", &w.bx}, {"by", &w.by}, {"bz", &w.bz}, {"radius", &w.radius}};
    for (const auto& [name, v] : spheres) a.state(name, *v);
    w.order.checkpoint(a);
    a.state("rotation_arrays", w.rotation_index);
    w.rotation.resize(w.rotation_index.size());
    for (std::vector<double>& r : w.rotation) a.state("rotation_state", r);
    a.section("contacts");
    a.state("checked_speed", w.checked_speed);
    a.state("contact_a", w.contact_a);
    a.state("contact_b", w.contact_b);
    a.state("contact_history", w.contact_history);
    a.state("dissipated_damping", w.damping);
    if constexpr (has_long_range) {
      a.section("long range");
      const std::pair<const char*, std::vector<double>*> force[] = {
          {"force_x", &w.lr_fx}, {"force_y", &w.lr_fy}, {"force_z", &w.lr_fz}};
      for (const auto& [name, v] : force) a.state(name, *v);
      a.state("energy", w.lr_energy);
      a.state("work", w.lr_work);
      a.state("initial_energy", w.lr_energy0);
    }
    // Every policy's parameters (compared on load); their state is above or rebuilt.
    using Params = grains::mpi::detail::PolicyParams<Archive>;
    const auto one = [&]<class P>(P& p) {
      Params pa{a, Params::Kind::other, 0, {}};
      if constexpr (std::is_same_v<P, typename roles::neighbor_type>)
        pa.kind = Params::Kind::lists;
      else if constexpr (std::is_same_v<P, std::remove_cvref_t<decltype(this->rotation())>>)
        pa.kind = Params::Kind::rotation;
      grains::detail::checkpoint_policy(pa, p);
      if (!pa.refused.empty())
        throw std::logic_error(std::string(who) + ": the policy " +
                               grains::detail::type_name(typeid(P).name()) + " keeps state ('" +
                               pa.refused +
                               "') that a checkpoint over ranks does not gather yet; its run "
                               "cannot be checkpointed on ranks");
    };
    std::apply([&](auto&... p) { (one(p), ...); }, policies_);
    if constexpr (Base::uses_default_rotation) one(Base::default_rotation_);
  }
  /// The doubles of one owned body in a checkpoint's gather: its id, its 30 arrays, its spheres'
  /// offsets and radii, its rotation state, its long-range force.
  std::size_t record_width() const {
    return 1 + BodyArrays::array_names.size() + 4 * spb + state_.size() + (has_long_range ? 3 : 0);
  }
  /// Each owned body's id (its bits) and 30 arrays, and with `whole` the rest of its checkpoint
  /// record (record_width), in local order.
  std::vector<double> pack_owned(bool whole) const {
    std::vector<double> out;
    out.reserve(owned_block_.size() *
                (whole ? record_width() : 1 + BodyArrays::array_names.size()));
    for (std::size_t l = 0; l < bodies_.size(); ++l) {
      if (!owned_[l]) continue;
      out.push_back(std::bit_cast<double>(gid_[l]));
      for (const auto* a : bodies_.arrays()) out.push_back((*a)[l]);
      if (!whole) continue;
      for (std::size_t m = 0; m < spb; ++m) {
        const std::size_t sp = l * spb + m;
        for (const double v :
             {spheres_.bx[sp], spheres_.by[sp], spheres_.bz[sp], spheres_.radius[sp]})
          out.push_back(v);
      }
      for (const AlignedVector<double>* a : state_) out.push_back((*a)[l]);
      if constexpr (has_long_range) {
        const Eigen::Vector3d f = lr_.force(l);
        for (int k = 0; k < 3; ++k) out.push_back(f[k]);
      }
    }
    return out;
  }
  /// Each owned body's id (its bits) and its spheres' 7 arrays, sphere by sphere.
  std::vector<double> pack_spheres() const {
    std::vector<double> out;
    out.reserve(owned_block_.size() * (1 + 7 * spb));
    for (std::size_t l = 0; l < bodies_.size(); ++l) {
      if (!owned_[l]) continue;
      out.push_back(std::bit_cast<double>(gid_[l]));
      for (std::size_t m = 0; m < spb; ++m)
        for (const auto* a : spheres_.double_arrays()) out.push_back((*a)[l * spb + m]);
    }
    return out;
  }
  static void sort_records(std::vector<Record>& r) {
    std::sort(r.begin(), r.end(), [](const Record& x, const Record& y) {
      return x.a < y.a || (x.a == y.a && x.b < y.b);
    });
  }
  /// Every rank's `mine`, in rank order, on rank 0 (empty elsewhere). Collective.
  std::vector<double> gather_root(const std::vector<double>& mine, const char* where) const {
    const int n = grains::mpi::detail::as_count(mine.size(), where);
    std::vector<int> counts(static_cast<std::size_t>(ranks_)), displs(counts.size() + 1, 0);
    grains::mpi::detail::check(MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_),
                               where, "MPI_Gather");
    for (std::size_t r = 0; r < counts.size(); ++r) displs[r + 1] = displs[r] + counts[r];
    std::vector<double> all(rank_ == 0 ? static_cast<std::size_t>(displs.back()) : 0);
    grains::mpi::detail::check(MPI_Gatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(),
                                           displs.data(), MPI_DOUBLE, 0, comm_),
                               where, "MPI_Gatherv");
    return all;
  }
  /// Rank 0's error (empty: none) thrown on every rank as a CheckpointError. Collective.
  void share_error(std::string error) const {
    int length = rank_ == 0 ? static_cast<int>(error.size()) : 0;
    grains::mpi::detail::check(MPI_Bcast(&length, 1, MPI_INT, 0, comm_), who, "MPI_Bcast");
    error.resize(static_cast<std::size_t>(length));
    grains::mpi::detail::check(MPI_Bcast(error.data(), length, MPI_CHAR, 0, comm_), who,
                               "MPI_Bcast");
    if (!error.empty()) throw CheckpointError(error);
  }
  /// Every field adds its energy as terms per body (ExactFieldEnergy).
  static constexpr bool fields_sum_exactly =
      ((!Field<Policies> || ExactFieldEnergy<Policies>)&&...);
  static constexpr std::size_t record_doubles = 2 + history_doubles;

  /// f(), a std::exception kept as this rank's failure for the next vote (a throw on one rank
  /// alone would leave the others waiting in a collective).
  template <class F>
  void guarded(F&& f) {
    try {
      f();
    } catch (const std::exception& e) {
      if (error_.empty()) error_ = e.what();
    }
  }
  StepOutcome vote(bool stale) {
    StepVote v;
    v.rebuild = stale;
    v.max_impact_speed = error_.empty() ? fastest_ : 0.0;
    v.error = error_;
    fastest_ = 0.0;
    try {
      return all_vote(v, comm_);
    } catch (...) {
      failed_ = true;
      throw;
    }
  }

  // ---- the step's passes, on a team of this rank's threads ----------------------------------

  /// The team of a step over this rank's bodies (owned and ghosts), its shares planned from the
  /// pairs each body owns (as the Simulation's, engine/step_schedule.hpp) and its flags cleared.
  int start_team() {
    return schedule_.start_step(bodies_.size(), [&](std::span<parallel::BodyLoad> load) {
      contact_.owned_load(load);
      if constexpr (has_long_range) lr_.owned_load(load);
    });
  }
  /// f(first, last) for each run of owned bodies within [b, e) (a thread's share).
  template <class F>
  void for_owned_in(std::size_t b, std::size_t e, F&& f) const {
    auto run = std::partition_point(owned_runs_.begin(), owned_runs_.end(),
                                    [&](const auto& r) { return r.second <= b; });
    for (; run != owned_runs_.end() && run->first < e; ++run)
      f(std::max(b, run->first), std::min(e, run->second));
  }

  /// The first half kick, the drift, the placement, the forces cleared and the ranged fields:
  /// grains::Simulation's first_half_kick and drift_and_place, each thread on the owned bodies of
  /// its share, on `team` threads. Returns whether an owned sphere moved past half the Verlet
  /// skin (or the body list is stale).
  bool first_half(double h, int team) {
    const double reach = grains::detail::tunnelling_fraction * extent_.min_radius;
    const double fast2 = reach * reach / (dt() * dt());
    schedule_.run_team(team, [&] {
      schedule_.for_shares(bodies_.size(), [&](std::size_t b, std::size_t e, int t) {
        if (kick_share(h, true, b, e, t)) return;  // the step stops after the team
        unsigned char& moved = schedule_.flag(Schedule::moved_flag, t);
        unsigned char& stale = schedule_.flag(Schedule::stale_flag, t);
        for_owned_in(b, e, [&](std::size_t f, std::size_t l) {
          const unsigned char m = grains::detail::drift_range(bodies_, f, l, dt(), fast2);
          moved |= m;
          if (m) return;
          place_spheres(f, l);
          if constexpr (turns) grains::detail::update_world_omega(bodies_, f, l);
          bodies_.clear_forces(f, l);
          add_fields(true, f, l);
          stale |= neighbors().needs_rebuild(spheres_, f * spb, l * spb);
        });
      });
    });
    if (schedule_.any_flag(Schedule::kicked_flag)) return fail_non_finite();
    const unsigned moved = schedule_.any_flag(Schedule::moved_flag);
    if (moved & 1) return fail_non_finite();
    if (moved) return fail_too_fast();
    bool stale = schedule_.any_flag(Schedule::stale_flag) != 0;
    // The body list's test over every body here: the owned ones are current, and each ghost is
    // another rank's owned body, tested there.
    if constexpr (has_long_range) stale |= neighbors().bodies_need_rebuild(bodies_);
    return stale;
  }
  /// The second half kick (grains::Simulation::second_half_kick) of the owned bodies of this
  /// thread's share.
  void second_half(double h) {
    schedule_.for_shares(bodies_.size(), [&](std::size_t b, std::size_t e, int t) {
      kick_share(h, false, b, e, t);
    });
  }
  /// A half kick of the owned bodies of share [b, e) of thread t and the rotation's half: `pre`,
  /// the scheme's pre_force (the isotropic path's kick and drift); else its post_force and the
  /// world angular velocities (the isotropic kick). A non-finite body raises the thread's flag:
  /// returns whether it is raised.
  bool kick_share(double h, bool pre, std::size_t b, std::size_t e, int t) {
    unsigned char& kicked = schedule_.flag(Schedule::kicked_flag, t);
    for_owned_in(b, e, [&](std::size_t f, std::size_t l) {
      const unsigned char k = grains::detail::kick_range(bodies_, f, l, h);
      kicked |= k;
      if (k) return;
      if constexpr (turns) {
        const RotationBatch batch = grains::detail::rotation_batch(bodies_, f, l - f);
        if (pre) {
          rotation().pre_force(batch, dt());
        } else {
          rotation().post_force(batch, dt());
          grains::detail::update_world_omega(bodies_, f, l);
        }
      } else if (pre) {
        rot::isotropic_kick_drift(bodies_, h, dt(), f, l);
      } else {
        rot::isotropic_kick_sync(bodies_, h, f, l);
      }
    });
    return kicked != 0;
  }
  /// The forces at the positions of this step, the owned bodies' forces cleared and their ranged
  /// fields added: the other fields, the sphere and wall contacts, each body summing its own, as
  /// grains::Simulation::forces runs them (in a team: each thread the pieces of its share; outside
  /// one, at initialize(), each pass on threads of its own); `in_step`: then the long-range work
  /// of the force after it. Ghosts are evaluated too (their sums are never used). False where a
  /// serial part failed.
  bool forces(bool in_step) {
    const std::span<const SpherePair> pairs(pairs_);
    const std::span<const grains::detail::BodyIndexPair> lr(lr_pairs_);
    schedule_.once([&] {
      add_fields(false, 0, bodies_.size());
      contact_.prepare(pairs.size(), spheres_.size());
      if constexpr (has_long_range) {
        lr_.prepare(lr, bodies_.size());
        lr_.count_bodies(owned_);
      }
    });
    if (schedule_.failed()) return false;
    const std::size_t n = contact_.template run_on_share<has_boundary>(
        schedule_, pairs, spheres_, bodies_, dt(), walls_, wall_pair());
    if constexpr (has_long_range)
      lr_.run_on_share(schedule_, lr, potential(), double(spb), bodies_);
    schedule_.sync();
    schedule_.once([&] {
      if constexpr (has_long_range) lr_.sum_energy();
      const auto keep = [&](double fastest) { fastest_ = std::max(fastest_, fastest); };
      contact_.tally(n, keep);
      if constexpr (has_boundary) contact_.tally_walls(walls_, keep);
    });
    if (schedule_.failed()) return false;
    contact_.template gather_on_share<has_boundary>(schedule_, n, bodies_, walls_);
    // Each body sums its pairs in list order, as the Simulation's (ghosts too: unused); in a step
    // then the work of the force after it (the owned bodies', count_bodies above).
    if constexpr (has_long_range) lr_.gather_on_share(schedule_, bodies_, in_step, dt());
    return !schedule_.failed();
  }
  /// Half of the long-range work (LongRangePass::add_work_half) of the owned bodies.
  void add_long_range_work() requires has_long_range {
    lr_.count_bodies(owned_);
    lr_.add_work_half(bodies_, dt());
  }
  const auto& potential() const requires has_long_range {
    return roles::template get<typename roles::long_range_type>(policies_);
  }
  double cutoff() const {
    if constexpr (has_long_range)
      return potential().cutoff();
    else
      return 0.0;
  }
  /// grains::Simulation's check every check_interval steps (the angular velocities).
  void run_checks() {
    std::uint64_t any = 0;
    for (const auto& [b, e] : owned_runs_)
      for (std::size_t i = b; i < e; ++i)
        any |= grains::detail::non_finite(bodies_.wx[i] + bodies_.wy[i] + bodies_.wz[i]);
    if (any) {
      fail_non_finite();
      return;
    }
    if constexpr (turns) {  // the scheme's limit over the owned bodies (the serial run's check)
      const BodyArrays o = owned_copy();
      const TimeStepLimit limit =
          rotation().time_step_limit(grains::detail::rotation_batch(o, 0, o.size()));
      if (dt() > limit.max_dt && error_.empty()) error_ = UnsafeTimeStep(dt(), limit).what();
    }
  }

  /// The rotation scheme started on this rank's bodies, as grains::Simulation::initialize starts
  /// it on the scene once the forces at t0 are there (the owned bodies' are the serial run's; a
  /// ghost's state is never used: a ghost does not turn, and a body arriving at a rank brings its
  /// own). Its per-body state is the arrays of doubles its checkpoint names with one entry per
  /// body: they travel with their bodies (owned_now, assemble); a state array of another type is
  /// refused. Which arrays those are is agreed over the
  /// ranks (a rank without bodies cannot tell). Collective.
  void start_rotation() {
    guarded([&] { rotation().initialize(grains::detail::rotation_batch(bodies_), dt()); });
    grains::mpi::detail::DoubleArrays c;
    rotation().checkpoint(c);
    if (!c.other.empty())  // the same scheme type on every rank: every rank refuses alike
      throw std::logic_error(std::string(who) + ": the rotation scheme's state '" + c.other[0] +
                             "' is an array of another kind than AlignedVector<double>, which "
                             "cannot travel with its bodies; keep per-body state in "
                             "AlignedVector<double>");
    const std::vector<AlignedVector<double>*>& all = c.out;
    if (all.size() > 64)
      throw std::logic_error(std::string(who) + ": a rotation scheme with more than 64 arrays");
    std::uint64_t mask = 0;
    if (bodies_.size() > 0)
      for (std::size_t a = 0; a < all.size(); ++a)
        if (all[a]->size() == bodies_.size()) mask |= std::uint64_t{1} << a;
    grains::mpi::detail::check(MPI_Allreduce(MPI_IN_PLACE, &mask, 1, MPI_UINT64_T, MPI_BOR, comm_),
                               who, "MPI_Allreduce");
    state_.clear();
    state_index_.clear();
    for (std::size_t a = 0; a < all.size(); ++a)
      if (mask & (std::uint64_t{1} << a)) {
        state_.push_back(all[a]);
        state_index_.push_back(static_cast<std::uint32_t>(a));
      }
    for (AlignedVector<double>* v : state_) v->resize(bodies_.size(), 0.0);
  }

  /// The owned bodies alone, in their order (for the messages of a failure).
  BodyArrays owned_copy() const {
    BodyArrays o;
    o.resize(owned_block_.size());
    std::size_t k = 0;
    auto out = o.arrays();
    const auto in = bodies_.arrays();
    for (std::size_t l = 0; l < bodies_.size(); ++l)
      if (owned_[l]) {
        for (std::size_t a = 0; a < in.size(); ++a) (*out[a])[k] = (*in[a])[l];
        ++k;
      }
    return o;
  }
  std::uint32_t owned_user_body(std::size_t k) const {
    return user_body(static_cast<std::uint32_t>(gid_[owned_local_sorted_[k]]));
  }
  /// This rank's failure: grains::Simulation's message for the first owned body not finite.
  bool fail_non_finite() {
    const BodyArrays o = owned_copy();
    std::string m = grains::detail::non_finite_message(
        o, [&](std::size_t k) { return owned_user_body(k); }, step_count_ + 1, time_, dt());
    if (m.empty())
      m = "grains::Simulation: a non-finite value appeared at step " +
          std::to_string(step_count_ + 1) + " but was gone when looked for";
    if (error_.empty()) error_ = m;
    return false;
  }
  /// This rank's failure: its fastest owned body, as grains::Simulation names it.
  bool fail_too_fast() {
    const BodyArrays o = owned_copy();
    const grains::detail::TimeStepGuard<roles, std::remove_cvref_t<decltype(rotation())>> g{
        policies_, rotation(), extent_, o, spheres_, material_};
    const UnsafeTimeStep e(
        dt(), g.too_fast(step_count_ + 1, [&](std::uint32_t k) { return owned_user_body(k); }));
    if (error_.empty()) error_ = e.what();
    return false;
  }

  // ---- bodies between ranks -----------------------------------------------------------------

  /// The tiles (over the bounding box of the centres, each at least the ghost width wide), cut
  /// among the ranks by their bodies (every rank holds the whole scene here: the same cuts).
  void make_layout() {
    Eigen::Vector3d lower = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d upper = -lower;
    for (std::size_t i = 0; i < total_; ++i) {
      lower = lower.cwiseMin(bodies_.position(i));
      upper = upper.cwiseMax(bodies_.position(i));
    }
    double width = ghost_width(extent_.max_reach, neighbors().skin());
    if constexpr (has_long_range)
      width = ghost_width(extent_.max_reach, neighbors().skin(), cutoff(), neighbors().body_skin());
    if (total_ == 0) lower = upper = Eigen::Vector3d::Zero();
    // Tiles along the stored order where the box allows (each rank's owned bodies then lie in
    // few runs), else the finest grid of the ghost width.
    const std::optional<TileGrid> along = TileGrid::along_body_order(lower, upper, width);
    upper = upper.cwiseMax(lower + Eigen::Vector3d::Constant(width));  // a flat scene too
    const TileGrid grid = along ? *along : TileGrid::with_edge(lower, upper, width);
    std::vector<double> cost(grid.count(), 0.0);
    for (std::size_t i = 0; i < total_; ++i)
      cost[grid.curve_position(grid.tile_of(bodies_.position(i)))] += 1.0;
    layout_.emplace(grid, cut_curve(cost, ranks_), width, comm_);
  }

  /// New cuts of the same tiles by the work of the last lists (Balance): each owned body weighs
  /// its per-body passes and the pairs this rank evaluates for it (a pair with a ghost counts for
  /// the owned body; the thread shares' weights, engine/step_schedule.hpp), in the tile of its
  /// centre now; `measured` scales a rank's weights so that they sum to its compute time since
  /// the last cut [ns]. The tiles' costs are summed over the ranks as integers (exact: the same
  /// costs, so the same cuts, on every rank). Collective.
  void recut() {
    constexpr const char* where = "grains::mpi::DistributedSimulation (balance)";
    const TileGrid grid = layout_->grid();  // a copy: the layout is replaced below
    std::vector<parallel::BodyLoad> load(bodies_.size());
    const bool live = contact_.active.size() >= pairs_.size();
    for (std::size_t p = 0; p < pairs_.size(); ++p) {
      std::uint32_t b = spheres_.owner[pairs_[p].i];
      if (!owned_[b]) b = spheres_.owner[pairs_[p].j];
      ++load[b].listed;
      if (live) load[b].touching += contact_.active[p];
    }
    for (const grains::detail::BodyIndexPair& p : lr_pairs_)
      ++load[owned_[p.i] ? p.i : p.j].long_range;
    std::vector<std::uint64_t> cost(grid.count(), 0);
    std::uint64_t model = 0;
    for (std::size_t l = 0; l < bodies_.size(); ++l)
      if (owned_[l]) {
        const std::uint64_t w = body_weight(load[l]);
        cost[grid.curve_position(layout_->tile_of(bodies_, l))] += w;
        model += w;
      }
    if (balance_ == Balance::measured && model > 0 && compute_ > compute_at_cut_) {
      const double ns_per_weight = (compute_ - compute_at_cut_) * 1e9 / static_cast<double>(model);
      for (std::uint64_t& c : cost)
        c = static_cast<std::uint64_t>(std::llround(static_cast<double>(c) * ns_per_weight));
    }
    compute_at_cut_ = compute_;
    grains::mpi::detail::check(
        MPI_Allreduce(MPI_IN_PLACE, cost.data(), grains::mpi::detail::as_count(cost.size(), where),
                      MPI_UINT64_T, MPI_SUM, comm_),
        where, "MPI_Allreduce");
    const std::vector<double> weights(cost.begin(), cost.end());
    std::vector<std::size_t> cuts = cut_curve(weights, ranks_);
    // Only a gain past the tolerance moves bodies: a measured time's noise would move some at
    // every rebuild.
    const double was = costliest_rank(cost, layout_->offsets()), gets = costliest_rank(cost, cuts);
    if (!(was > (1.0 + balance_tolerance_) * gets)) return;
    ++recuts_;
    const double width = layout_->ghost_width();
    layout_.emplace(grid, std::move(cuts), width, comm_);
  }
  /// The largest sum of `cost` over one rank's range of the curve under `offsets`.
  static double costliest_rank(std::span<const std::uint64_t> cost,
                               std::span<const std::size_t> offsets) {
    std::uint64_t most = 0;
    for (std::size_t r = 0; r + 1 < offsets.size(); ++r) {
      std::uint64_t sum = 0;
      for (std::size_t p = offsets[r]; p < offsets[r + 1]; ++p) sum += cost[p];
      most = std::max(most, sum);
    }
    return static_cast<double>(most);
  }
  static std::uint64_t body_weight(const parallel::BodyLoad& l) {
    using namespace grains::detail;
    return body_pass_weight + piece_floor_weight + (gather_weight + contact_weight) * l.touching +
           listed_pair_weight * l.listed + long_range_weight * l.long_range;
  }
  /// This rank's CPU time [s]: its thread's on one thread, its process's (every thread of its
  /// teams) on several; the wall clock where the system has no such clock. A rank's compute,
  /// not the time it waited for a core.
  double cpu_seconds() const {
#if defined(CLOCK_THREAD_CPUTIME_ID)
    timespec t{};
    if (clock_gettime(threads() > 1 ? CLOCK_PROCESS_CPUTIME_ID : CLOCK_THREAD_CPUTIME_ID, &t) == 0)
      return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
#endif
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }

  /// The owned bodies as they are now, for a migration.
  BodyBlock owned_now() const {
    BodyBlock o;
    o.extra_per_body = 4 * spb + state_.size();
    o.resize(owned_block_.size());
    // owned_local_sorted_: the owned bodies' places, ascending (assemble()).
    copy_bodies(bodies_, o.bodies, o.size(), [&](std::size_t k) { return owned_local_sorted_[k]; });
    for (std::size_t k = 0; k < o.size(); ++k) {
      const std::size_t l = owned_local_sorted_[k];
      o.id[k] = gid_[l];
      put_spheres(o, k, l);
    }
    return o;
  }
  /// Every body of the whole scene (held on every rank, in stored order) on rank 0, its id its
  /// stored place, with its spheres and rotation state; the other ranks' blocks empty.
  BodyBlock all_on_rank_0() const {
    BodyBlock all;
    all.extra_per_body = 4 * spb + state_.size();
    if (rank_ == 0) {
      all.resize(total_);
      copy_bodies(bodies_, all.bodies, total_, [](std::size_t i) { return i; });
      for (std::size_t i = 0; i < total_; ++i) {
        all.id[i] = i;
        put_spheres(all, i, i);
      }
    }
    return all;
  }
  /// Body i's sphere offsets and radii into block slot k (from local or stored body i).
  void put_spheres(BodyBlock& block, std::size_t k, std::size_t i) const {
    double* e = block.extra.data() + k * block.extra_per_body;
    for (std::size_t m = 0; m < spb; ++m) {
      const std::size_t s = i * spb + m;
      e[4 * m] = spheres_.bx[s];
      e[4 * m + 1] = spheres_.by[s];
      e[4 * m + 2] = spheres_.bz[s];
      e[4 * m + 3] = spheres_.radius[s];
    }
    for (std::size_t a = 0; a < state_.size() && 4 * spb + a < block.extra_per_body; ++a)
      e[4 * spb + a] = (*state_[a])[i];
  }
  /// to's bodies 0 .. n-1 are from's bodies source(k), array by array (each array a stream).
  template <class From>
  static void copy_bodies(const BodyArrays& from, BodyArrays& to, std::size_t n, From&& source) {
    const auto in = from.arrays();
    auto out = to.arrays();
    for (std::size_t a = 0; a < in.size(); ++a) {
      const double* i = in[a]->data();
      double* o = out[a]->data();
      for (std::size_t k = 0; k < n; ++k) o[k] = i[source(k)];
    }
  }

  /// visit(a, b, history, I, J) for every live sphere contact (global spheres a < b of local
  /// bodies I, J) and wall contact (Record::wall_flag | plane, global sphere, history, I, I) of
  /// the last evaluation.
  template <class Visit>
  void live_contacts(Visit&& visit) const {
    const auto global_sphere = [&](std::uint32_t s) { return gid_[s / spb] * spb + s % spb; };
    for (std::size_t p = 0; p < contact_.keys.size(); ++p)
      if (contact_.active[p]) {
        const SpherePair k = contact_.keys[p];
        visit(global_sphere(k.i), global_sphere(k.j), contact_.history.get(contact_.slot_of[p]),
              spheres_.owner[k.i], spheres_.owner[k.j]);
      }
    if constexpr (has_boundary)
      walls_.for_each_live_key([&](std::uint32_t plane, std::uint32_t s, const History& h) {
        visit(Record::wall_flag | plane, global_sphere(s), h, spheres_.owner[s], spheres_.owner[s]);
      });
  }
  static void append_record(std::vector<double>& out, std::uint64_t a, std::uint64_t b,
                            const History& h) {
    out.push_back(std::bit_cast<double>(a));
    out.push_back(std::bit_cast<double>(b));
    const auto* bytes = reinterpret_cast<const unsigned char*>(&h);
    for (std::size_t f = 0; f < history_doubles; ++f) {
      double v;
      std::memcpy(&v, bytes + f * sizeof(double), sizeof(double));
      out.push_back(v);
    }
  }
  static std::vector<Record> read_records(const std::vector<double>& in) {
    std::vector<Record> out(in.size() / record_doubles);
    for (std::size_t r = 0; r < out.size(); ++r) {
      const double* d = in.data() + r * record_doubles;
      out[r].a = std::bit_cast<std::uint64_t>(d[0]);
      out[r].b = std::bit_cast<std::uint64_t>(d[1]);
      auto* bytes = reinterpret_cast<unsigned char*>(&out[r].history);
      std::memcpy(bytes, d + 2, sizeof(History));
    }
    return out;
  }
  std::vector<double> all_gather(const std::vector<double>& mine, const char* where) const {
    const int n = grains::mpi::detail::as_count(mine.size(), where);
    std::vector<int> counts(static_cast<std::size_t>(ranks_)), displs(counts.size() + 1, 0);
    grains::mpi::detail::check(MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm_),
                               where, "MPI_Allgather");
    for (std::size_t r = 0; r < counts.size(); ++r) displs[r + 1] = displs[r] + counts[r];
    std::vector<double> all(static_cast<std::size_t>(displs.back()));
    grains::mpi::detail::check(MPI_Allgatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(),
                                              displs.data(), MPI_DOUBLE, comm_),
                               where, "MPI_Allgatherv");
    return all;
  }

  /// The live contacts this rank owns a body of, each sent to the ranks that will own its bodies
  /// (a contact of two owners goes from both: the copies are bit-identical, and one is kept).
  /// Collective. Returns the records this rank receives.
  std::vector<double> send_histories() {
    constexpr const char* where = "grains::mpi::DistributedSimulation (contact histories)";
    const auto R = static_cast<std::size_t>(ranks_);
    std::vector<std::vector<double>> to(R);
    std::vector<int> next(bodies_.size());
    for (std::size_t l = 0; l < bodies_.size(); ++l)
      next[l] = layout_->owner_of_tile(layout_->tile_of(bodies_, l));
    live_contacts(
        [&](std::uint64_t a, std::uint64_t b, const History& h, std::uint32_t I, std::uint32_t J) {
          if (!owned_[I] && !owned_[J]) return;  // a ghost pair: its history may be incomplete here
          append_record(to[static_cast<std::size_t>(next[I])], a, b, h);
          if (next[J] != next[I]) append_record(to[static_cast<std::size_t>(next[J])], a, b, h);
        });
    std::vector<int> sc(R), sd(R + 1, 0), rc(R), rd(R + 1, 0);
    for (std::size_t r = 0; r < R; ++r) {
      sc[r] = grains::mpi::detail::as_count(to[r].size(), where);
      sd[r + 1] = sd[r] + sc[r];
    }
    std::vector<double> out(static_cast<std::size_t>(sd[R]));
    for (std::size_t r = 0; r < R; ++r) std::copy(to[r].begin(), to[r].end(), out.begin() + sd[r]);
    grains::mpi::detail::check(MPI_Alltoall(sc.data(), 1, MPI_INT, rc.data(), 1, MPI_INT, comm_),
                               where, "MPI_Alltoall");
    for (std::size_t r = 0; r < R; ++r) rd[r + 1] = rd[r] + rc[r];
    std::vector<double> in(static_cast<std::size_t>(rd[R]));
    grains::mpi::detail::check(MPI_Alltoallv(out.data(), sc.data(), sd.data(), MPI_DOUBLE,
                                             in.data(), rc.data(), rd.data(), MPI_DOUBLE, comm_),
                               where, "MPI_Alltoallv");
    return in;
  }

  /// At a rebuild (and at initialize, `first`): the histories to their new owners, `owned` to
  /// their ranks (migrate), the ghosts exchanged anew, this rank's bodies in stored order, and
  /// its lists rebuilt with the histories carried over by global key. Collective.
  void redistribute(BodyBlock owned, bool first, const std::vector<Record>* resumed = nullptr) {
    if (!first && balance_ != Balance::fixed) recut();
    std::vector<double> received;
    if (!first) received = send_histories();
    std::vector<std::uint64_t> before;
    if (!first)
      for (std::size_t l = 0; l < bodies_.size(); ++l)
        if (owned_[l]) before.push_back(gid_[l]);
    migrate(*layout_, owned);
    owned_block_ = std::move(owned);
    std::optional<GhostExchange> previous = std::move(exchange_);
    exchange_.emplace(*layout_, owned_block_, ghost_block_, previous ? &*previous : nullptr);
    guarded([&] {
      assemble();
      if (!first)
        for (const std::uint64_t id : owned_block_.id)
          arrived_ += !std::binary_search(before.begin(), before.end(), id);
      relist(resumed != nullptr ? held(*resumed) : read_records(received));
    });
  }
  /// This rank's bodies (owned and ghosts) in stored order, their spheres placed.
  void assemble() {
    const std::size_t no = owned_block_.size(), ng = ghost_block_.size(), n = no + ng;
    std::vector<std::pair<std::uint64_t, std::size_t>> order(n);  // (id, owned k | ghost no + g)
    for (std::size_t k = 0; k < no; ++k) order[k] = {owned_block_.id[k], k};
    for (std::size_t g = 0; g < ng; ++g) order[no + g] = {ghost_block_.id[g], no + g};
    std::sort(order.begin(), order.end());
    bodies_.resize(n);
    spheres_.resize(n * spb);
    std::vector<AlignedVector<double>> state(state_.size(), AlignedVector<double>(n, 0.0));
    gid_.resize(n);
    owned_.assign(n, 0);
    owned_local_.assign(no, 0);
    ghost_local_.assign(ng, 0);
    owned_local_sorted_.clear();
    for (std::size_t l = 0; l < n; ++l) {
      const std::size_t src = order[l].second;
      const bool own = src < no;
      const BodyBlock& block = own ? owned_block_ : ghost_block_;
      const std::size_t k = own ? src : src - no;
      gid_[l] = order[l].first;
      owned_[l] = own;
      (own ? owned_local_[k] : ghost_local_[k]) = l;
      if (own) owned_local_sorted_.push_back(l);
      const double* e = block.extra.data() + k * block.extra_per_body;
      for (std::size_t m = 0; m < spb; ++m) {
        const std::size_t s = l * spb + m;
        spheres_.bx[s] = e[4 * m];
        spheres_.by[s] = e[4 * m + 1];
        spheres_.bz[s] = e[4 * m + 2];
        spheres_.radius[s] = e[4 * m + 3];
        spheres_.owner[s] = static_cast<std::uint32_t>(l);
      }
      for (std::size_t a = 0; a < state.size() && 4 * spb + a < block.extra_per_body; ++a)
        state[a][l] = e[4 * spb + a];
    }
    for (std::size_t a = 0; a < state.size(); ++a) *state_[a] = std::move(state[a]);
    {  // the bodies' arrays, each a stream: the owned bodies' and the ghosts' merged in order
      const auto own = owned_block_.bodies.arrays(), ghost = ghost_block_.bodies.arrays();
      auto out = bodies_.arrays();
      for (std::size_t a = 0; a < out.size(); ++a) {
        const double *o = own[a]->data(), *g = ghost[a]->data();
        double* d = out[a]->data();
        for (std::size_t l = 0; l < n; ++l) {
          const std::size_t src = order[l].second;
          d[l] = src < no ? o[src] : g[src - no];
        }
      }
    }
    owned_runs_.clear();
    for (std::size_t l = 0; l < n;) {
      if (!owned_[l]) {
        ++l;
        continue;
      }
      std::size_t e = l;
      while (e < n && owned_[e]) ++e;
      owned_runs_.emplace_back(l, e);
      l = e;
    }
    place_spheres(0, n);
  }
  /// Of a resumed checkpoint's contacts, those whose bodies this rank holds.
  std::vector<Record> held(const std::vector<Record>& all) const {
    const auto here = [&](std::uint64_t s) {
      return std::binary_search(gid_.begin(), gid_.end(), s / spb);
    };
    std::vector<Record> out;
    for (const Record& c : all)
      if (here(c.b) && (c.wall() || here(c.a))) out.push_back(c);
    return out;
  }
  /// The local body of global id g (it is here: a contact's bodies are within the ghost width).
  std::uint32_t local_of(std::uint64_t g) const {
    const auto it = std::lower_bound(gid_.begin(), gid_.end(), g);
    if (it == gid_.end() || *it != g)
      throw std::logic_error(std::string(who) + ": a carried contact names body " +
                             std::to_string(g) + ", which this rank does not hold");
    return static_cast<std::uint32_t>(it - gid_.begin());
  }
  std::uint32_t local_sphere(std::uint64_t s) const {
    return local_of(s / spb) * static_cast<std::uint32_t>(spb) +
           static_cast<std::uint32_t>(s % spb);
  }
  /// The lists of this rank's spheres: the neighbour list's pairs with an owned body (a pair of
  /// two ghosts is another rank's), the walls' candidates, and the carried histories in place.
  void relist(std::vector<Record> carried) {
    std::sort(carried.begin(), carried.end(), [](const Record& x, const Record& y) {
      return x.a < y.a || (x.a == y.a && x.b < y.b);
    });
    std::vector<SpherePair> keys;
    std::vector<History> hist;
    std::vector<std::uint64_t> wall_keys;
    std::vector<History> wall_hist;
    const std::size_t ns = spheres_.size();
    for (std::size_t r = 0; r < carried.size(); ++r) {
      const Record& c = carried[r];
      if (r > 0 && carried[r - 1].a == c.a && carried[r - 1].b == c.b) {
        if (std::memcmp(&carried[r - 1].history, &c.history, sizeof(History)) != 0)
          throw std::logic_error(std::string(who) +
                                 ": two ranks' copies of a contact's history differ");
        continue;
      }
      if (c.wall()) {
        wall_keys.push_back((c.a & ~Record::wall_flag) * ns + local_sphere(c.b));
        wall_hist.push_back(c.history);
      } else {
        keys.push_back({local_sphere(c.a), local_sphere(c.b)});
        hist.push_back(c.history);
      }
    }
    list_threads();
    neighbors().rebuild(spheres_, 0.0);
    ++rebuilds_;
    schedule_.lists_changed();
    pairs_.clear();
    for (const SpherePair& p : neighbors().pairs())
      if (owned_[spheres_.owner[p.i]] || owned_[spheres_.owner[p.j]]) pairs_.push_back(p);
    if constexpr (has_long_range) {
      neighbors().rebuild_bodies(bodies_, cutoff());
      lr_pairs_.clear();
      for (const auto& p : neighbors().body_pairs())
        if (owned_[p.i] || owned_[p.j]) lr_pairs_.push_back({p.i, p.j});
      lr_.start(bodies_.size(), false);
    }
    contact_.saved_keys = std::move(keys);
    contact_.saved_history = std::move(hist);
    contact_.relist(std::span<const SpherePair>(pairs_), spheres_, bodies_, pair_of_bodies());
    if constexpr (has_boundary)
      walls_.rebuild(spheres_, bodies_.size(), neighbors().skin(), std::move(wall_keys),
                     std::move(wall_hist));
  }

  /// Spheres of bodies [first, last) at their bodies' poses. Where the touch bound tracks the
  /// spheres, each one's path grows by its move, as in grains::Simulation: every placement
  /// between two full touch tests is counted (the ghosts' too: their pairs are evaluated here).
  void place_spheres(std::size_t first, std::size_t last) {
    double* path = contact_.path.size() == spheres_.size() ? contact_.path.data() : nullptr;
    grains::detail::place_spheres<spb>(bodies_, spheres_, first, last, path);
  }
  /// The ghosts' moving fields from their owners (one message each way per neighbour), and
  /// their spheres placed. Collective.
  void update_ghosts() {
    exchange_->update(bodies_, owned_local_, bodies_, ghost_local_, ghost_block_.size());
    for (const std::size_t l : ghost_local_) place_spheres(l, l + 1);
  }

  MPI_Comm comm_;
  int rank_ = 0, ranks_ = 1;
  std::size_t total_ = 0;
  std::optional<RankLayout> layout_;
  /// In migrate()'s and the exchange's orders, as the last rebuild left them: the steps' ghost
  /// updates go from and to bodies_ (update_ghosts).
  BodyBlock owned_block_, ghost_block_;
  std::optional<GhostExchange> exchange_;
  std::vector<std::uint64_t> gid_;   ///< [local body] its global id (stored place), ascending
  std::vector<std::uint8_t> owned_;  ///< [local body] owned here
  std::vector<std::size_t> owned_local_, ghost_local_;  ///< block slot -> local body
  std::vector<std::size_t> owned_local_sorted_;         ///< the owned local bodies, ascending
  std::vector<std::pair<std::size_t, std::size_t>> owned_runs_;  ///< [first, last) of owned
  std::vector<SpherePair> pairs_;  ///< the listed pairs with an owned body, sorted by (i, j)
  std::vector<grains::detail::BodyIndexPair>
      lr_pairs_;          ///< the listed body pairs with an owned body, likewise
  double fastest_ = 0.0;  ///< largest first impact since the last vote [m/s]
  std::string error_;     ///< this rank's failure since the last vote
  bool failed_ = false;   ///< a vote threw: the run stopped
  std::size_t arrived_ = 0;
  std::vector<AlignedVector<double>*> state_;  ///< the rotation scheme's per-body arrays
  std::vector<std::uint32_t> state_index_;     ///< their places among the scheme's arrays
  Balance balance_ = Balance::measured;
  double balance_tolerance_ = 0.05;
  std::size_t recuts_ = 0;
  double compute_ = 0.0;         ///< this rank's compute since initialize() [s] (cpu_seconds)
  double compute_at_cut_ = 0.0;  ///< compute_ at the last cut [s]
};

}  // namespace grains::mpi
