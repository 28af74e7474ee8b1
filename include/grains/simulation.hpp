#pragma once
// grains::Simulation<Particle, Policies...>: one DEM scene composed from policies at compile time,
// a facade over named collaborators: the policies' roles (engine/policy_roles.hpp), the time-step
// guard (engine/time_step_guard.hpp), the step's schedule on threads (engine/step_schedule.hpp),
// the user numbering (state/user_order.hpp) and the passes (passes/), each owning its state and
// its checkpoint fields. step() names the stages of kick-drift-kick (velocity Verlet); after it
// every array is synchronous at time(). A role the pack does not name costs nothing. The
// trajectory is the same to the bit for any thread count (docs/design.md, "Threads"); bodies are
// stored along a space-filling curve, and the API always uses add_particle() indices.
// initialize() refuses a step any policy does not tolerate (UnsafeTimeStep); during the run a
// contact's first impact faster than the step was checked for is checked again, a non-finite
// state stops the run at once (NonFiniteState, naming the body), and every check_interval steps
// the rotation limit is checked.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/engine/scene_state.hpp>
#include <grains/passes/stiff_damping_settings.hpp>
#include <grains/rotation/isotropic.hpp>
#include <span>
#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

namespace grains {

template <ParticleShape Particle, class... Policies>
class Simulation : detail::SceneState<Particle, Policies...> {
  using Base = detail::SceneState<Particle, Policies...>;
  using roles = typename Base::roles;
  // The state and what follows from it alone (engine/scene_state.hpp).
  using Base::policies_, Base::default_rotation_, Base::bodies_, Base::spheres_, Base::contact_,
      Base::walls_, Base::stiff_, Base::lr_, Base::turning_, Base::last_rotation_report_,
      Base::settings_, Base::schedule_, Base::order_, Base::extent_, Base::material_, Base::time_,
      Base::step_count_, Base::rebuilds_, Base::stamp_, Base::initialized_;
  using Base::rotation, Base::law, Base::neighbors, Base::dt, Base::user_body, Base::guard,
      Base::checked_speed_or_estimate, Base::check_first_impacts, Base::run_checks,
      Base::stop_too_fast, Base::stop_non_finite, Base::require_initialized,
      Base::require_not_initialized, Base::require_body, Base::derive_after_load, Base::pair_list,
      Base::body_pair_list, Base::current_body_pairs, Base::wall_pair, Base::pair_of_bodies,
      Base::validate_policies, Base::check_setup, Base::start_contacts, Base::rebuild_neighbors,
      Base::add_fields;

 public:
  using particle_type = Particle;
  using Base::has_contact_law;
  using Base::has_long_range;
  using Base::spheres_per_body;
  /// True when the pack names a rotation integrator.
  static constexpr bool names_rotation_integrator = roles::names_rotation_integrator;
  /// An anisotropic particle in a pack without one gets grains::DefaultRotation.
  using Base::uses_default_rotation;
  /// True when rotation goes through a RotationIntegrator (named or default); false: the exact
  /// isotropic path (world-frame kick, exponential drift, no gyroscopic term).
  using Base::has_boundary;
  using Base::has_neighbor_search;
  using Base::has_rotation_integrator;
  static constexpr std::size_t field_count = roles::field_count;
  /// True when the contact law can integrate its normal damping implicitly (HertzMindlin's
  /// stiff_damping) and the scene names grains::ImplicitDamping (passes/stiff_damping.hpp).
  using Base::implicit_damping_possible;
  /// True when the contact law has several materials (grains::Materials): set_material().
  using Base::has_materials;
  /// Steps between the cheap run-time checks (rotation limit, finite state).
  static constexpr std::size_t check_interval = 64;

  explicit Simulation(Policies... policies) : Base(std::move(policies)...) { validate_policies(); }
  /// Some of the policies, each once and in any order; those left out are default-constructed
  /// (grains::ImplicitDamping, a default neighbour search, ...).
  template <class... Given>
  requires(sizeof...(Given) < sizeof...(Policies) &&
           detail::PolicySelection<Given...>::template of<
               Policies...>) explicit Simulation(Given... given)
      : Base(std::move(given)...) {
    validate_policies();
  }
  Simulation() requires(std::is_default_constructible_v<Policies>&&...) { validate_policies(); }

  /// The policy of type P in the pack.
  template <class P>
  P& policy() {
    return std::get<P>(policies_);
  }
  template <class P>
  const P& policy() const {
    return std::get<P>(policies_);
  }

  /// Adds one particle with its body frame (principal axes) at `orientation` (body -> world).
  /// Returns its body index. All particles must be added before initialize().
  std::size_t add_particle(const Particle& shape, const Eigen::Vector3d& position,
                           const Eigen::Quaterniond& orientation = Eigen::Quaterniond::Identity(),
                           const Eigen::Vector3d& velocity = Eigen::Vector3d::Zero(),
                           const Eigen::Vector3d& omega_world = Eigen::Vector3d::Zero()) {
    if (initialized_)
      throw std::logic_error(
          "grains::Simulation::add_particle: particles must be added before initialize()");
    const std::size_t b = bodies_.size();
    detail::check_particle(shape, b, position, orientation, velocity, omega_world);
    detail::store_body(bodies_, shape, b, position, orientation.normalized(), velocity,
                       omega_world);
    detail::store_spheres(spheres_, extent_, shape, b);
    place_spheres(b, b + 1);  // this body only: adding N particles costs O(N)
    if constexpr (has_materials) material_.push_back(0);
    order_.added(static_cast<std::uint32_t>(b));  // after an initialize() that threw
    ++stamp_;
    return b;
  }

  /// Body i's material: an index into the contact law's Materials::materials (0 until set).
  /// Before initialize().
  void set_material(std::size_t i, std::uint32_t material) requires has_materials {
    if (initialized_)
      throw std::logic_error(
          "grains::Simulation::set_material: materials are set before initialize()");
    require_body(i, "set_material");
    if (material >= law().size())
      throw std::invalid_argument(
          "grains::Simulation::set_material: material " + std::to_string(material) +
          " does not exist: the contact law has " + std::to_string(law().size()) + " (0 ... " +
          std::to_string(law().size() - 1) + "); add it to Materials::materials");
    material_[order_.stored(i)] = material;
  }
  std::uint32_t material(std::size_t i) const requires has_materials {
    require_body(i, "material");
    return material_[order_.stored(i)];
  }

  /// How bodies are stored in memory (default: along a space-filling curve, sorted at
  /// initialize()). Indices the API hands out and takes are always the add_particle() indices.
  void set_body_order(BodyOrder order) {
    require_not_initialized("set_body_order", "the order is chosen at initialize()");
    settings_.body_order = order;
  }
  /// Threads the simulation's passes run on. 0 (the default) is OpenMP's default team size, which
  /// honours OMP_NUM_THREADS (else all cores); 1 runs serially. The trajectory, the energies and
  /// every reported number are the same to the bit for any count (docs/design.md, "Threads").
  /// More than one thread in a program compiled without OpenMP is refused.
  void set_threads(int threads) {
    schedule_.set_threads(threads, "grains::Simulation::set_threads");
  }
  /// The thread count in use.
  int threads() const noexcept { return schedule_.threads(); }
  /// The least bodies per thread for a step to start a team (default 512; starting a team and
  /// its barriers cost more than a smaller share saves, docs/performance.md); fewer bodies run on
  /// fewer threads. The stiff damping's conjugate-gradient solve takes it as its least contacts
  /// per thread. Changes speed only, never a result. Tests set it low to run small scenes on every
  /// thread.
  void set_min_bodies_per_thread(std::size_t bodies) {
    if (bodies == 0)
      throw std::invalid_argument(
          "grains::Simulation::set_min_bodies_per_thread: the count must be >= 1");
    schedule_.set_min_bodies_per_thread(bodies);
  }
  /// Sets the time step [s]; checked against every policy's limit at initialize().
  void set_time_step(double dt) {
    if (!(dt > 0.0) || !std::isfinite(dt))
      throw std::invalid_argument(
          "grains::Simulation::set_time_step: dt must be positive and "
          "finite, got " +
          message_number(dt));
    settings_.time_step = dt;
  }
  /// The largest relative impact speed the scene expects [m/s], for the contact-duration limit.
  /// Default: twice the fastest initial body (translation plus rotation at its reach) plus, with a
  /// uniform field such as gravity, the speed of a fall across the scene's height (walls, or the
  /// particles' extent without walls): bodies falling together meet at the speeds collisions give
  /// them. Faster impacts during the run are caught at their first contact step.
  void set_expected_impact_speed(double v) {
    if (!(v >= 0.0) || !std::isfinite(v))
      throw std::invalid_argument(
          "grains::Simulation::set_expected_impact_speed: the speed must be "
          "finite and >= 0 [m/s], got " +
          message_number(v));
    settings_.expected_impact_speed = v;
  }
  /// Accept particles that overlap each other or a wall at initialize() (a restart from a saved
  /// state; the contact history then starts empty; a sphere centre outside a wall is still an
  /// error). Off by default: overlaps at the start are an error.
  void accept_initial_overlaps(bool accept) { settings_.accept_initial_overlaps = accept; }
  /// Whether the contacts' energies are tracked (default: yes; RunSettings::energy_tracking):
  /// without, the step skips their terms and ledgers and energy() is refused; the trajectory is
  /// the same to the bit either way (docs/performance.md). A checkpoint keeps the choice.
  void set_energy_tracking(bool on) {
    require_not_initialized("set_energy_tracking",
                            "the contacts' energies are tracked from the start or not at all");
    settings_.energy_tracking = on;
  }
  /// The run's settings (set by the setters above).
  const RunSettings& settings() const noexcept { return settings_; }

  /// The impact speed the time step is (or will be) checked for [m/s].
  double expected_impact_speed() const { return Base::expected_speed(); }
  /// The tightest time-step limit of all policies for the current state.
  TimeStepLimit time_step_limit() const { return guard().limit(checked_speed_or_estimate()); }

  /// Validates the set-up, refuses an unsafe dt, computes the forces at t0. Called by step() if
  /// the user did not.
  void initialize() {
    if (initialized_) return;
    check_setup();
    if constexpr (has_contact_law) contact_.set_checked_speed(expected_impact_speed());
    guard().refuse_unsafe(settings_.time_step, checked_speed_or_estimate());
    if (settings_.body_order == BodyOrder::space_filling && order_.identity())
      order_.sort(bodies_, spheres_, material_);
    place_spheres();
    if constexpr (has_contact_law) start_contacts();
    if constexpr (has_long_range) lr_.start(bodies_.size(), !roles::has_body_list);
    compute_forces();
    if constexpr (has_long_range) lr_.set_initial_energy();
    if constexpr (has_rotation_integrator)
      rotation().initialize(detail::rotation_batch(bodies_), dt());
    // The first drift's damping impulse, as at the end of every step.
    if constexpr (implicit_damping_possible)
      if (contact_.kernel.implicit_damping()) stiff_damping(true);
    initialized_ = true;
    ++stamp_;
  }

  /// Advances the scene by one time step, in its stages, on one team of threads for the whole
  /// step (a team costs about two barriers to start), each thread on its share of the bodies.
  void step() {
    if (!initialized_) initialize();
    const int team = schedule_.start_step(bodies_.size(), [&](std::span<parallel::BodyLoad> load) {
      if constexpr (has_contact_law) contact_.owned_load(load);
      if constexpr (has_long_range) lr_.owned_load(load);
    });
    if constexpr (has_rotation_integrator) turning_.start(bodies_.size());
    schedule_.run_step(
        team, [&] { return first_half_kick() && drift_and_place(); },  // the list may be stale
        [&] { rebuild_neighbors(); },                                  // then rebuilt between teams
        [&] { forces(true) && second_half_kick(); });
    end_step();
  }

  void run(std::size_t steps) {
    for (std::size_t n = 0; n < steps; ++n) step();
  }

  double time() const noexcept { return time_; }      ///< [s]
  double time_step() const noexcept { return dt(); }  ///< [s]
  std::size_t step_count() const noexcept { return step_count_; }
  std::size_t body_count() const noexcept { return bodies_.size(); }
  /// The bodies, indexed as add_particle() numbered them. With BodyOrder::space_filling this is a
  /// copy in that order, refreshed at the first call after each step (O(N)); keep the reference
  /// for the loop, not the call per element.
  const BodyArrays& bodies() const { return order_.bodies(bodies_, spheres_, stamp_); }
  /// The primary spheres, body b's at b * spheres_per_body ... (add_particle() numbering).
  const SphereArrays& spheres() const { return order_.spheres(bodies_, spheres_, stamp_); }
  const RotationReport& last_rotation_report() const noexcept { return last_rotation_report_; }
  /// The stiff damping's solves so far (a law with stiff_damping; passes/stiff_damping.hpp):
  /// iterations per solve, the last residual. Kept in checkpoints.
  const StiffDampingReport& stiff_damping_report() const noexcept requires
      implicit_damping_possible {
    return stiff_.report();
  }
  const StiffDampingSolver& stiff_damping_solver() const noexcept requires
      implicit_damping_possible {
    return stiff_.settings;
  }
  /// How the stiff damping's impulses are solved (method, tolerance, iteration cap, relaxation);
  /// refused, naming the member, unless 0 < tolerance < 1, max_iterations >= 1 and
  /// 0 < relaxation < 2, and the two conjugate-gradient methods where the law clamps Eq. 5 (also
  /// checked by initialize(), for a law changed in between).
  void set_stiff_damping_solver(const StiffDampingSolver& s) requires implicit_damping_possible {
    stiff_.configure(s, detail::prepared_kernel(law()));
  }
  /// Sphere-sphere contacts at the last force evaluation.
  std::size_t contact_count() const noexcept {
    if constexpr (has_contact_law)
      return contact_.contacts;
    else
      return 0;
  }
  /// Sphere-wall contacts at the last force evaluation.
  std::size_t wall_contact_count() const noexcept {
    if constexpr (has_contact_law)
      return walls_.contacts();
    else
      return 0;
  }
  /// Neighbour-list rebuilds so far (the first build included).
  std::size_t rebuild_count() const noexcept { return rebuilds_; }

  /// Calls visit(const ContactView&) for every contact of the last force evaluation (sphere-sphere
  /// pairs, then sphere-wall contacts), with the force the step applied; the geometry is that of
  /// the current positions, which the evaluation used. Allocates nothing. Call after initialize().
  template <class Visit>
  void for_each_contact(Visit&& visit) const requires has_contact_law {
    require_initialized("for_each_contact");
    const auto& S = spheres_;
    contact_.for_each(
        pair_list(), S,
        [&](std::uint32_t a, std::uint32_t b, const auto& g, const Eigen::Vector3d& force) {
          visit(ContactView{user_body(S.owner[a]), user_body(S.owner[b]), order_.user_sphere(a),
                            order_.user_sphere(b), g.normal, g.point, g.overlap, force});
        });
    if constexpr (has_boundary) {
      walls_.for_each(
          S, [&](std::uint32_t s, std::uint32_t k, const auto& g, const Eigen::Vector3d& force) {
            visit(ContactView{user_body(S.owner[s]), ContactView::no_body, order_.user_sphere(s), k,
                              g.normal, g.point, g.overlap, force});
          });
    }
  }

  /// Writes the whole state to `file` (format: docs/checkpoint.md), atomically: a crash leaves
  /// the old file or the new one. A Simulation built with the same policies and parameters that
  /// loads it (load_checkpoint) steps on bit-identically to this one. Call after initialize().
  /// The same with extra(archive): fields of the caller's own after the scene's, named as a
  /// policy's checkpoint() does (a program's loop state: rows written, next output time, ...);
  /// the same function given to load_checkpoint reads them back.
  /// `file` is a std::filesystem::path or a string naming one; the program includes
  /// <grains/engine/scene_checkpoint.hpp> (or <grains/grains.hpp>).
  template <class File, class Extra = detail::NoExtraFields>
  void save_checkpoint(const File& file, Extra&& extra = {}) const {
    if constexpr (checkpoint_io<File>()) {
      require_initialized("save_checkpoint");
      auto& self = const_cast<Simulation&>(*this);  // the Saver only reads
      detail::SceneFile<File>::save(
          file, [&](auto& a) { self.template checkpoint_fields<Simulation>(a); }, extra);
    }
  }
  /// Replaces this scene by the one saved in `file`: bodies, spheres, contacts and their
  /// histories, time, step count, energies, the neighbour lists and the rotation scheme's state.
  /// Call it on a Simulation built with the same policy types and parameters and no particles;
  /// the thread count stays this one's (results do not depend on it). A file from another scene
  /// type, another format version, with other parameters, cut off or corrupted is refused
  /// (CheckpointError, naming the first difference), and this Simulation is left as it was; extra
  /// (see save_checkpoint) may have run when a file is refused after it.
  template <class File, class Extra = detail::NoExtraFields>
  void load_checkpoint(const File& file, Extra&& extra = {}) {
    if constexpr (checkpoint_io<File>()) {
      if (initialized_ || bodies_.size() != 0)
        throw std::logic_error(
            "grains::Simulation::load_checkpoint: call it on a Simulation that has no "
            "particles and has not stepped (the checkpoint holds the whole scene)");
      Simulation loaded = *this;
      detail::SceneFile<File>::load(
          file, [&](auto& a) { loaded.template checkpoint_fields<Simulation>(a); }, extra);
      loaded.derive_after_load();
      *this = std::move(loaded);
    }
  }

  /// The long-range force on body i at the last force evaluation [N] (world frame).
  Eigen::Vector3d long_range_force(std::size_t i) const requires has_long_range {
    require_initialized("long_range_force");
    require_body(i, "long_range_force");
    return lr_.force(order_.stored(i));
  }

  /// Energies now. With contacts or a long-range potential the stored energies come from the last
  /// force evaluation, so call it after initialize() (or a step). Each is an exact sum of its
  /// terms (ExactSum), rounded once: one per body for the kinetic and field energies and for the
  /// contacts' (each body's ledger, BodyArrays::contact_elastic and the rest), one per pair and
  /// step for the long range. Its bits do not depend on the thread count, nor on the rank count of
  /// a grains::mpi::DistributedSimulation. O(N).
  EnergyReport energy() const {
    if constexpr (has_contact_law || has_long_range) require_initialized("energy");
    if constexpr (has_contact_law)
      if (!settings_.energy_tracking)
        throw std::logic_error(
            "grains::Simulation::energy: this run does not track the contacts' energies "
            "(set_energy_tracking(false)); call set_energy_tracking(true) before initialize()");
    EnergyReport e;
    ExactSum translation, turning, field;
    detail::add_kinetic(translation, turning, bodies_, 0, bodies_.size());
    Base::add_field_energies(field, 0, bodies_.size());
    e.kinetic_translation = translation.value();
    e.kinetic_rotation = turning.value();
    e.field_potential = field.value();
    if constexpr (has_contact_law) {
      ExactSum elastic, damping = contact_.damping, friction;
      detail::add_contact_energies(elastic, damping, friction, bodies_, 0, bodies_.size());
      e.elastic = elastic.value();
      e.dissipated_damping = damping.value();
      e.dissipated_friction = friction.value();
    }
    if constexpr (has_long_range) {
      // V(t) - V(t0) = -W for a continuous potential; what is left is the jumps (plus the
      // trapezoid's O(dt^2) error of W).
      e.long_range = lr_.energy();
      e.long_range_jumps = lr_.jumps();
    }
    return e;
  }

 private:
  using rotation_type = typename roles::rotation_type;
  using neighbor_type = typename roles::neighbor_type;
  using History = typename roles::History;
  using Schedule = detail::StepSchedule<roles::share_align>;
  static constexpr bool turns_by_share = roles::turns_by_share;
  static constexpr bool shares_test_skin = roles::shares_test_skin;
  static constexpr std::size_t block_size =
      detail::ContactPass<typename roles::contact_law_type>::block_size;
  /// Whether the checkpoint I/O was included; one clear error where it was not.
  template <class File>
  static constexpr bool checkpoint_io() {
    static_assert(detail::Defined<detail::SceneFile<File>>,
                  "grains::Simulation::save_checkpoint and load_checkpoint need the checkpoint "
                  "I/O: #include <grains/engine/scene_checkpoint.hpp> (or <grains/grains.hpp>)");
    return detail::Defined<detail::SceneFile<File>>;
  }

  // ---- the step's stages, in step order ----------------------------------------------------

  /// First half kick, v += dt/2 F/m, and the rotation's first half (pre_force: q to t + dt; the
  /// isotropic path's kick and exact drift), each share its own bodies; a scheme that takes the
  /// whole scene turns it on one thread. A non-finite body stops its share, the step at the wait.
  bool first_half_kick() {
    const double h = 0.5 * dt();
    for_shares([&](std::size_t b, std::size_t e, int t) {
      unsigned char& kicked = schedule_.flag(Schedule::kicked_flag, t);
      kicked = detail::kick_range(bodies_, b, e,
                                  h);  // with the check of every step (it reads the forces anyway)
      if (kicked) return;
      if constexpr (!has_rotation_integrator)
        rot::isotropic_kick_drift(bodies_, h, dt(), b, e);
      else if constexpr (turns_by_share)
        turn(true, b, e);
    });
    if constexpr (!turns_by_share) {
      if (stopped()) return false;
      schedule_.once([&] { turn(true, 0, bodies_.size()); });
    }
    return true;
  }
  /// Drift and placement: x += dt v (a body faster than tunnelling_fraction x the smallest
  /// radius per step stops the step), the spheres' world positions and the world angular
  /// velocities, the forces cleared and the ranged fields added, and each share's spheres tested
  /// against the Verlet skin. False where the step stopped.
  bool drift_and_place() {
    // With contacts, a body may move at most tunnelling_fraction x the smallest radius per step.
    const double reach = has_contact_law ? detail::tunnelling_fraction * extent_.min_radius
                                         : std::numeric_limits<double>::infinity();
    const double fast2 = reach * reach / (dt() * dt());
    for_shares([&](std::size_t b, std::size_t e, int t) {
      if (schedule_.flag(Schedule::kicked_flag, t)) return;
      unsigned char& moved = schedule_.flag(Schedule::moved_flag, t);
      moved = detail::drift_range(bodies_, b, e, dt(), fast2);
      if (moved) return;
      place_spheres(b, e);
      if constexpr (has_rotation_integrator) detail::update_world_omega(bodies_, b, e);
      bodies_.clear_forces(b, e);
      add_fields(true, b, e);
      if constexpr (shares_test_skin)
        schedule_.flag(Schedule::stale_flag, t) =
            neighbors().needs_rebuild(spheres_, b * spheres_per_body, e * spheres_per_body);
    });
    return !stopped();
  }
  /// The forces at the new positions, the bodies' forces already zero (in a step, `in_step`, or at
  /// t0): fields, sphere and wall contacts and long range piece by piece, each thread running the
  /// pieces of its bodies, then each body gathers its own. False where a serial part failed.
  bool forces(bool in_step) {
    schedule_.once([&] { fields_and_lists(in_step); });
    if (schedule_.failed()) return false;
    std::size_t n = 0;              // touching sphere pairs
    if constexpr (has_contact_law)  // sphere and wall contacts
      n = contact_.template run_on_share<has_boundary>(schedule_, pair_list(), spheres_, bodies_,
                                                       dt(), walls_, wall_pair());
    if constexpr (has_long_range)
      lr_.run_on_share(schedule_, current_body_pairs(),
                       roles::template get<typename roles::long_range_type>(policies_),
                       double(spheres_per_body), bodies_);
    schedule_.sync();
    schedule_.once([&] { tally(n); });
    if (schedule_.failed()) return false;
    if constexpr (has_contact_law)
      contact_.template gather_on_share<has_boundary>(schedule_, n, bodies_, walls_);
    if constexpr (has_long_range) lr_.gather_on_share(schedule_, bodies_, in_step, dt());
    return !schedule_.failed();
  }
  /// Second half kick, v += dt/2 F/m, and the rotation's second half (post_force: omega
  /// synchronous at t + dt; the isotropic path's kick).
  bool second_half_kick() {
    const double h = 0.5 * dt();
    for_shares([&](std::size_t b, std::size_t e, int t) {
      unsigned char& kicked = schedule_.flag(Schedule::kicked_flag, t);
      kicked = detail::kick_range(bodies_, b, e, h);
      if (kicked) return;
      if constexpr (!has_rotation_integrator) {
        // Torques changed the world omega; keep the body-frame copy in step.
        if constexpr (has_contact_law)
          rot::isotropic_kick_sync(bodies_, h, b, e);
        else
          rot::isotropic_kick(bodies_, h, b, e);
      } else if constexpr (turns_by_share) {
        turn(false, b, e);
      }
    });
    if constexpr (has_rotation_integrator && !turns_by_share) {
      if (stopped()) return false;
      schedule_.once([&] { turn(false, 0, bodies_.size()); });
    }
    return true;
  }
  /// After the team: the second kick's check, the stiff damping's impulses, time and the
  /// periodic checks.
  void end_step() {
    if (schedule_.any_flag(Schedule::kicked_flag)) stop_non_finite();
    if constexpr (implicit_damping_possible)
      if (contact_.kernel.implicit_damping()) stiff_damping(false);
    if constexpr (has_rotation_integrator) last_rotation_report_ = turning_.report(bodies_.size());
    time_ += dt();
    ++step_count_;
    ++stamp_;
    if (step_count_ % check_interval == 0) run_checks();
  }

  // ---- the stages' parts ---------------------------------------------------------------------

  /// Serial, before the contacts: the long-range work so far, the fields without a ranged
  /// add_forces, the neighbour list rebuilt when stale (a step's shares tested their spheres
  /// already where shares_test_skin), and the passes' sizes.
  void fields_and_lists(bool in_step) {
    if constexpr (has_long_range)
      if (in_step) lr_.add_work_half(bodies_, dt());
    add_fields(false, 0, bodies_.size());
    if constexpr (has_contact_law) {
      if constexpr (has_neighbor_search)
        if (!(in_step && shares_test_skin) && neighbors().needs_rebuild(spheres_))
          rebuild_neighbors();
      contact_.prepare(pair_list().size(), spheres_.size());
    }
    if constexpr (has_long_range) lr_.prepare(body_pair_list(), bodies_.size());
  }
  /// Serial: the energies in block order (sphere contacts, walls, long range), each first impact
  /// faster than the step was checked for checked again.
  void tally(std::size_t n) {
    if constexpr (has_contact_law) {
      const auto check = [&](double fastest) { check_first_impacts(fastest); };
      contact_.tally(n, check);
      if constexpr (has_boundary) contact_.tally_walls(walls_, check);
    }
    if constexpr (has_long_range) lr_.sum_energy();
  }
  /// The implicit normal damping of the next step, at the end of this one (StiffDamping).
  void stiff_damping(bool at_start) requires implicit_damping_possible {
    detail::WallPass<History>* walls = nullptr;
    if constexpr (has_boundary) walls = &walls_;
    stiff_.after_step(contact_, walls, bodies_, spheres_, pair_list(), rotation(), wall_pair(),
                      dt(), at_start, schedule_.threads(), schedule_.min_bodies_per_thread());
  }

  /// Where the touch bound tracks these spheres, each one's path grows by its move: every
  /// placement between two full touch tests is counted, whoever asks for it.
  void place_spheres(std::size_t first, std::size_t last) {
    double* path = nullptr;
    if constexpr (has_contact_law)
      if (contact_.path.size() == spheres_.size()) path = contact_.path.data();
    detail::place_spheres<spheres_per_body>(bodies_, spheres_, first, last, path);
  }
  /// Every sphere, and the world angular velocities the contacts use (one team for both).
  void place_spheres() {
    for_shares([&](std::size_t b, std::size_t e, int) {
      place_spheres(b, e);
      if constexpr (has_rotation_integrator) detail::update_world_omega(bodies_, b, e);
    });
  }
  /// The rotation pass's pre_force (pre) or post_force and world omega (!pre) for bodies
  /// [first, last) (detail::RotationPass::turn).
  void turn(bool pre, std::size_t first, std::size_t last) {
    turning_.turn(rotation(), pre, first, last, bodies_, dt());
  }

  /// The forces at t0 (initialize), outside a step.
  void compute_forces() {
    bodies_.clear_forces();
    add_fields(true, 0, bodies_.size());
    forces(false);
  }

  // ---- the schedule's calls for this scene ---------------------------------------------------

  template <class F>
  void for_shares(F&& f) {
    schedule_.for_shares(bodies_.size(), std::forward<F>(f));
  }
  /// After a wait: whether a kick or drift flagged a body (then the step stops, naming it).
  bool stopped() {
    return schedule_.stopped([&](bool non_finite) {
      if (non_finite) stop_non_finite();
      stop_too_fast();
    });
  }
};

}  // namespace grains
