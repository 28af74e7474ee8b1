#pragma once
// grains::Simulation<Particle, Policies...>: one DEM scene composed from policies at compile time.
//
// Order of one step (kick-drift-kick, i.e. velocity Verlet for translation):
//   1. kick:   v += dt/2 F/m ; rotation policy pre_force (advances q to t+dt)
//   2. drift:  x += dt v
//   3. place:  primary-sphere world positions and world angular velocities from (x, q)
//   4. forces: clear, fields (gravity), sphere-sphere contacts (neighbour list, rebuilt when its
//              skin is used up, contact history carried over by merging sorted pair lists),
//              sphere-wall contacts, long-range pair forces between body centres
//   5. kick:   v += dt/2 F/m ; rotation policy post_force (omega synchronous at t+dt)
// After step() every array is synchronous at time(). A policy kind the scene does not name is not
// stored and its pass is removed at compile time (if constexpr), so leaving it out costs nothing.
// Contact forces act at the contact point (the middle of the overlap), so each contact gives both
// bodies a force and a torque (world frame, about their centres of mass); the contact-point
// velocity uses the world angular velocities owx, owy, owz. The contact pass runs in blocks of
// SIMD lanes (contact/contact_block.hpp; docs/design.md, "The contact pass"). It allocates nothing,
// calls nothing virtually and looks nothing up by hash; history sits beside the pair list.
// Threads (set_threads, OMP_NUM_THREADS): a step runs on one team of threads, each on its own
// share of the bodies in every pass (owner computes, shares of measured equal work), and the
// trajectory is the same to the bit for any thread count: each contact writes its own outputs,
// each body sums its own contacts in list order, and sums across pieces of work are formed in
// piece order (docs/design.md, "Threads"). Bodies are stored along a space-filling curve,
// sorted at initialize(); the API always uses add_particle() indices ("Body order").
// Time-step safety: initialize() refuses a step any policy does not tolerate (UnsafeTimeStep names
// the term, its value and a safe step); during the run every new contact's impact speed is
// compared with the speed the limit was computed for (and the limit recomputed for a faster one),
// every step a non-finite force, torque, velocity or position stops the run at once (naming the
// body), and every check_interval steps the rotation limit is checked.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <optional>
#include <ranges>
#include <span>
#include <vector>
#include <algorithm>
#include <array>
#include <filesystem>
#include <typeinfo>
#if defined(__GNUG__)
#include <cxxabi.h>
#include <cstdlib>
#endif

#include <grains/concepts.hpp>
#include <grains/contact/contact_block.hpp>
#include <grains/core/parallel.hpp>
#include <grains/core/share_plan.hpp>
#include <grains/core/policy_pack.hpp>
#include <grains/core/time_step_limit.hpp>
#include <grains/core/vectorize.hpp>
#include <grains/io/checkpoint.hpp>
#include <grains/passes/contact_blocks.hpp>
#include <grains/passes/contact_pass.hpp>
#include <grains/passes/groups.hpp>
#include <grains/passes/long_range_pass.hpp>
#include <grains/passes/rotation_pass.hpp>
#include <grains/passes/stiff_damping.hpp>
#include <grains/passes/translation.hpp>
#include <grains/passes/wall_pass.hpp>
#include <grains/rotation/default.hpp>
#include <grains/rotation/isotropic.hpp>
#include <grains/rotation/quaternion_math.hpp>
#include <grains/state/body_arrays.hpp>
#include <grains/state/body_order.hpp>

namespace grains {

namespace detail {
template <class>
inline constexpr bool always_false = false;

template <class T> struct is_contact_law : std::bool_constant<ContactLaw<T>> {};
template <class T> struct is_long_range : std::bool_constant<LongRangePotential<T>> {};
template <class T> struct is_rotation : std::bool_constant<RotationIntegrator<T>> {};
template <class T> struct is_neighbor : std::bool_constant<NeighborSearch<T>> {};
template <class T> struct is_boundary : std::bool_constant<Boundary<T>> {};
template <class T> struct is_field : std::bool_constant<Field<T>> {};

template <class T>
inline constexpr int policy_kinds = int{ContactLaw<T>} + int{LongRangePotential<T>} +
                                    int{RotationIntegrator<T>} + int{NeighborSearch<T>} +
                                    int{Boundary<T>} + int{Field<T>};

/// Instantiated once per policy type, so that the compiler's note names the offending type.
template <class T>
struct check_policy_type {
  static_assert(policy_kinds<T> != 0,
                "grains::Simulation: this policy type models no grains policy concept (ContactLaw, "
                "LongRangePotential, RotationIntegrator, NeighborSearch, Boundary, Field); check "
                "its members against the concept it is meant to model");
  static_assert(policy_kinds<T> <= 1,
                "grains::Simulation: this policy type models more than one policy concept, so its "
                "role is ambiguous; split it into one type per role");
  static constexpr bool ok = true;
};

/// Stand-in for an absent policy kind: an empty type that is never called.
struct Absent {};

struct NoContactState {};

template <class L, bool>
struct history_of {
  using type = char;
};
template <class L>
struct history_of<L, true> {
  using type = typename L::History;
};


struct NoLongRangeState {};
}  // namespace detail

/// The state became non-finite (NaN or infinite) during a step: which body, which quantity, when.
struct NonFiniteState : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// One contact as the last force evaluation saw it (Simulation::for_each_contact).
struct ContactView {
  static constexpr std::uint32_t no_body = 0xffffffffu;
  std::uint32_t body_i;    ///< body the force acts on
  std::uint32_t body_j;    ///< the other body (it gets −force), or no_body for a wall contact
  std::uint32_t sphere_i;  ///< primary sphere of body_i
  std::uint32_t sphere_j;  ///< primary sphere of body_j, or the wall's plane index
  Eigen::Vector3d normal;  ///< unit, from j (or the wall) towards i
  Eigen::Vector3d point;   ///< contact point, the middle of the overlap [m]
  double overlap;          ///< [m]
  Eigen::Vector3d force;   ///< on body_i, at the contact point [N]
  /// Component along the normal [N], > 0 pushes i away from j (Eq. 5 with its damping).
  double normal_force() const { return force.dot(normal); }
  /// A sphere-wall contact (there is no body j).
  bool wall() const { return body_j == no_body; }
};

/// Energies of the scene at the current time [J]. total() is conserved up to the integrator's
/// error (see docs/contacts.md for the stated tolerance); long_range_jumps is the energy the
/// discontinuities of a cut potential (Eq. 9 at 2 and 3 R_eff) inject without work, reported apart.
struct EnergyReport {
  double kinetic_translation = 0.0;  ///< sum 1/2 m v^2 [J]
  double kinetic_rotation = 0.0;     ///< sum 1/2 omega . I omega [J]
  double field_potential = 0.0;      ///< e.g. gravitational -m g . x [J]
  double elastic = 0.0;              ///< stored in the contacts now [J]
  double long_range = 0.0;           ///< long-range potential energy now [J]
  double dissipated_damping = 0.0;   ///< work done by normal damping since t0 [J]
  double dissipated_friction = 0.0;  ///< tangential work not stored elastically since t0 [J]
  double long_range_jumps = 0.0;     ///< change of V since t0 not done as work (cut-off jumps) [J]
  double kinetic() const { return kinetic_translation + kinetic_rotation; }
  double potential() const { return field_potential + elastic + long_range; }
  double dissipated() const { return dissipated_damping + dissipated_friction; }
  /// Mechanical energy plus what was dissipated, minus what the cut-off jumps injected.
  double total() const { return kinetic() + potential() + dissipated() - long_range_jumps; }
};

template <ParticleShape Particle, class... Policies>
class Simulation {
  static_assert((detail::check_policy_type<Policies>::ok && ...));
  static_assert(detail::count_v<detail::is_contact_law, Policies...> <= 1,
                "grains::Simulation: at most one ContactLaw may be given; this pack has several");
  static_assert(detail::count_v<detail::is_long_range, Policies...> <= 1,
                "grains::Simulation: at most one LongRangePotential may be given; this pack has "
                "several");
  static_assert(detail::count_v<detail::is_rotation, Policies...> <= 1,
                "grains::Simulation: at most one RotationIntegrator may be given; this pack has "
                "several");
  static_assert(detail::count_v<detail::is_neighbor, Policies...> <= 1,
                "grains::Simulation: at most one NeighborSearch may be given; this pack has several");
  static_assert(detail::count_v<detail::is_boundary, Policies...> <= 1,
                "grains::Simulation: at most one Boundary may be given; this pack has several");

 public:
  using particle_type = Particle;
  static constexpr std::size_t spheres_per_body = Particle::sphere_count;
  static constexpr bool has_contact_law = detail::count_v<detail::is_contact_law, Policies...> == 1;
  static constexpr bool has_long_range = detail::count_v<detail::is_long_range, Policies...> == 1;
  /// True when the pack names a rotation integrator.
  static constexpr bool names_rotation_integrator =
      detail::count_v<detail::is_rotation, Policies...> == 1;
  /// An anisotropic particle in a pack without one gets grains::DefaultRotation.
  static constexpr bool uses_default_rotation = !Particle::isotropic && !names_rotation_integrator;
  /// True when rotation goes through a RotationIntegrator (named or default); false: the exact
  /// isotropic path (world-frame kick, exponential drift, no gyroscopic term).
  static constexpr bool has_rotation_integrator = names_rotation_integrator || uses_default_rotation;
  static constexpr bool has_neighbor_search = detail::count_v<detail::is_neighbor, Policies...> == 1;
  static constexpr bool has_boundary = detail::count_v<detail::is_boundary, Policies...> == 1;
  static constexpr std::size_t field_count = detail::count_v<detail::is_field, Policies...>;
  /// True when the contact law can integrate its normal damping implicitly (HertzMindlin's
  /// stiff_damping; passes/stiff_damping.hpp).
  static constexpr bool implicit_damping_possible =
      StiffDampingLaw<typename detail::find_policy<detail::is_contact_law, detail::Absent, Policies...>::type>;
  /// True when the contact law has several materials (grains::Materials): set_material().
  static constexpr bool has_materials =
      MultiMaterialLaw<typename detail::find_policy<detail::is_contact_law, detail::Absent, Policies...>::type>;

  // Owner computes (docs/design.md, "Threads"): a step runs on one team, each thread on its own
  // share of the bodies (plan_shares), and the pieces of work that belong to bodies (contact
  // blocks, chunks of the pair lists, rotation slices) run on the thread that owns their first
  // body, so that a thread mostly reads what it wrote itself: a cache line another core wrote
  // costs several times a local one (docs/performance.md). A team starts only with at least
  // set_min_bodies_per_thread() bodies per thread. Where the threads start never changes a result.

  /// Steps between the cheap run-time checks (rotation limit, finite state).
  static constexpr std::size_t check_interval = 64;

  explicit Simulation(Policies... policies) : policies_(std::move(policies)...) {
    (validate_policy(std::get<Policies>(policies_)), ...);
  }
  Simulation() requires(std::is_default_constructible_v<Policies> && ...) {
    (validate_policy(std::get<Policies>(policies_)), ...);
  }

  /// The policy of type P in the pack.
  template <class P>
  P& policy() { return std::get<P>(policies_); }
  template <class P>
  const P& policy() const { return std::get<P>(policies_); }

  /// Adds one particle with its body frame (principal axes) at `orientation` (body -> world).
  /// Returns its body index. All particles must be added before initialize().
  std::size_t add_particle(const Particle& shape, const Eigen::Vector3d& position,
                           const Eigen::Quaterniond& orientation = Eigen::Quaterniond::Identity(),
                           const Eigen::Vector3d& velocity = Eigen::Vector3d::Zero(),
                           const Eigen::Vector3d& omega_world = Eigen::Vector3d::Zero()) {
    if (initialized_)
      throw std::logic_error("grains::Simulation::add_particle: particles must be added before "
                             "initialize()");
    const std::size_t b = bodies_.size();
    require_finite(position, "position", b);
    require_finite(velocity, "velocity", b);
    require_finite(omega_world, "omega_world", b);
    if (!orientation.coeffs().allFinite() || orientation.norm() == 0.0)
      throw std::invalid_argument("grains::Simulation::add_particle: particle " + std::to_string(b) +
                                  " has a zero or non-finite orientation quaternion");
    if (!(shape.mass() > 0.0) || !std::isfinite(shape.mass()))
      throw std::invalid_argument("grains::Simulation::add_particle: particle " + std::to_string(b) +
                                  " has a non-positive or non-finite mass");
    const Eigen::Vector3d I = shape.principal_moments();
    if (!(I.minCoeff() > 0.0) || !I.allFinite())
      throw std::invalid_argument("grains::Simulation::add_particle: particle " + std::to_string(b) +
                                  " has a non-positive or non-finite principal moment");

    const Eigen::Quaterniond q = orientation.normalized();
    bodies_.resize(b + 1);
    bodies_.set_position(b, position);
    bodies_.set_velocity(b, velocity);
    bodies_.set_orientation(b, q);
    bodies_.set_omega_world(b, omega_world);
    bodies_.set_omega_body(b, q.conjugate() * omega_world);
    bodies_.mass[b] = shape.mass();
    bodies_.inv_mass[b] = 1.0 / shape.mass();
    bodies_.ix[b] = I.x();
    bodies_.iy[b] = I.y();
    bodies_.iz[b] = I.z();

    const std::size_t s0 = spheres_.size();
    spheres_.resize(s0 + spheres_per_body);
    const auto& body_spheres = shape.body_spheres();
    double sphere_volume = 0.0, reach = 0.0;
    for (std::size_t k = 0; k < spheres_per_body; ++k) {
      const std::size_t s = s0 + k;
      const PrimarySphere& ps = body_spheres[k];
      if (!(ps.radius > 0.0) || !std::isfinite(ps.radius) || !ps.center.allFinite())
        throw std::invalid_argument("grains::Simulation::add_particle: particle " +
                                    std::to_string(b) + " has a primary sphere with a non-positive "
                                    "or non-finite radius or centre");
      spheres_.bx[s] = ps.center.x();
      spheres_.by[s] = ps.center.y();
      spheres_.bz[s] = ps.center.z();
      spheres_.radius[s] = ps.radius;
      spheres_.owner[s] = static_cast<std::uint32_t>(b);
      sphere_volume += 4.0 / 3.0 * M_PI * ps.radius * ps.radius * ps.radius;
      reach = std::max(reach, ps.center.norm() + ps.radius);
      min_radius_ = std::min(min_radius_, ps.radius);
      max_radius_ = std::max(max_radius_, ps.radius);
    }
    // Without the exact volume, the sum of the sphere volumes bounds the union from above, so the
    // density (which lengthens the Rayleigh time) from below.
    double volume = sphere_volume;
    if constexpr (ShapeWithVolume<Particle>) volume = shape.volume();
    min_density_ = std::min(min_density_, shape.mass() / volume);
    min_mass_ = std::min(min_mass_, shape.mass());
    max_mass_ = std::max(max_mass_, shape.mass());
    max_reach_ = std::max(max_reach_, reach);
    place_spheres(b, b + 1);  // this body only: adding N particles costs O(N)
    if constexpr (has_materials) material_.push_back(0);
    if (!order_.empty()) {  // after an initialize() that threw: the new body keeps its place
      order_.push_back(static_cast<std::uint32_t>(b));
      rank_.push_back(static_cast<std::uint32_t>(b));
    }
    ++stamp_;
    return b;
  }

  /// Body i's material: an index into the contact law's Materials::materials (0 until set).
  /// Before initialize().
  void set_material(std::size_t i, std::uint32_t material) requires has_materials {
    if (initialized_)
      throw std::logic_error("grains::Simulation::set_material: materials are set before initialize()");
    if (i >= bodies_.size())
      throw std::out_of_range("grains::Simulation::set_material: body " + std::to_string(i) + " does not exist (" +
                              std::to_string(bodies_.size()) + " bodies)");
    if (material >= law().size())
      throw std::invalid_argument("grains::Simulation::set_material: material " + std::to_string(material) +
                                  " does not exist: the contact law has " + std::to_string(law().size()) +
                                  " (0 ... " + std::to_string(law().size() - 1) + "); add it to Materials::materials");
    material_[order_.empty() ? i : rank_[i]] = material;
  }
  std::uint32_t material(std::size_t i) const requires has_materials {
    if (i >= bodies_.size())
      throw std::out_of_range("grains::Simulation::material: body " + std::to_string(i) + " does not exist (" +
                              std::to_string(bodies_.size()) + " bodies)");
    return material_[order_.empty() ? i : rank_[i]];
  }

  /// How bodies are stored in memory (default: along a space-filling curve, sorted at
  /// initialize()). Indices the API hands out and takes are always the add_particle() indices.
  void set_body_order(BodyOrder order) {
    if (initialized_)
      throw std::logic_error("grains::Simulation::set_body_order: the order is chosen at initialize(); "
                             "call set_body_order before it");
    body_order_ = order;
  }

  /// Threads the simulation's passes run on. 0 (the default) is OpenMP's default team size, which
  /// honours OMP_NUM_THREADS (else all cores); 1 runs serially. The trajectory, the energies and
  /// every reported number are the same to the bit for any count (docs/design.md, "Threads").
  /// More than one thread in a program compiled without OpenMP is refused.
  void set_threads(int threads) { threads_ = parallel::resolve_threads(threads, "grains::Simulation::set_threads"); }
  /// The thread count in use.
  int threads() const noexcept { return threads_; }
  /// The least bodies per thread for a step to start a team (default 512: starting one and its
  /// barriers cost about 15 µs a step on the development machine); fewer bodies run on fewer threads.
  /// The stiff damping's conjugate-gradient solve takes it as its least contacts per thread.
  /// Changes speed only, never a result. Tests set it low to run small scenes on every thread.
  void set_min_bodies_per_thread(std::size_t bodies) {
    if (bodies == 0)
      throw std::invalid_argument("grains::Simulation::set_min_bodies_per_thread: the count must be >= 1");
    share_bodies_ = bodies;
  }

  /// Sets the time step [s]; checked against every policy's limit at initialize().
  void set_time_step(double dt) {
    if (!(dt > 0.0) || !std::isfinite(dt))
      throw std::invalid_argument("grains::Simulation::set_time_step: dt must be positive and "
                                  "finite, got " + message_number(dt));
    dt_ = dt;
  }

  /// The largest relative impact speed the scene expects [m/s], for the contact-duration limit.
  /// Default: twice the fastest initial body (translation plus rotation at its reach) plus, with a
  /// uniform field such as gravity, the speed of a fall across the scene's height (walls, or the
  /// particles' extent without walls): bodies falling together meet at the speeds collisions give
  /// them. Faster impacts during the run are caught at their first contact step.
  void set_expected_impact_speed(double v) {
    if (!(v >= 0.0) || !std::isfinite(v))
      throw std::invalid_argument("grains::Simulation::set_expected_impact_speed: the speed must be "
                                  "finite and >= 0 [m/s], got " + message_number(v));
    expected_speed_ = v;
  }
  /// Accept particles that overlap each other or a wall at initialize() (a restart from a saved
  /// state; the contact history then starts empty; a sphere centre outside a wall is still an
  /// error). Off by default: overlaps at the start are an error.
  void accept_initial_overlaps(bool accept) { accept_overlaps_ = accept; }

  /// The impact speed the time step is (or will be) checked for [m/s].
  double expected_impact_speed() const {
    if (expected_speed_) return *expected_speed_;
    return estimate_impact_speed();
  }

  /// The tightest time-step limit of all policies for the current state.
  TimeStepLimit time_step_limit() const { return time_step_limit_at(checked_speed_or_estimate()); }

  /// Validates the set-up, refuses an unsafe dt, computes the forces at t0. Called by step() if
  /// the user did not.
  void initialize() {
    if (initialized_) return;
    if (!(dt_ > 0.0))
      throw std::logic_error("grains::Simulation::initialize: call set_time_step(dt) first");
    // Again here: policy<P>() may have changed a parameter since the constructor checked it.
    (validate_policy(std::get<Policies>(policies_)), ...);
    if constexpr (has_materials) check_materials();
    if constexpr (implicit_damping_possible && has_rotation_integrator) {
      if constexpr (!ImpulseAcceptingRotation<rotation_type>)
        if (detail::prepared_kernel(law()).implicit_damping())
          throw std::invalid_argument("grains::Simulation::initialize: the contact law's stiff damping changes the "
                                      "bodies' angular velocities after each step, which the rotation scheme " +
                                      std::string(rotation_type::name) + " cannot take (it has no "
                                      "add_angular_velocity and half_step_omega); use "
                                      "grains::ImplicitQuaternionLeapfrog (the default)");
    }
    if constexpr (implicit_damping_possible) {
      const auto kernel = detail::prepared_kernel(law());
      if (kernel.implicit_damping()) detail::StiffDamping::check_method(stiff_.settings, kernel.clamps());
    }
    if constexpr (has_contact_law) contact_.checked_speed = expected_impact_speed();
    check_time_step();
    if (body_order_ == BodyOrder::space_filling && order_.empty()) sort_bodies();
    place_spheres();
    if constexpr (has_contact_law) {
      if constexpr (has_boundary)
        walls_.start(boundary().planes(), spheres_, accept_overlaps_, [this](std::size_t s) {
          return "particle " + std::to_string(user_body(spheres_.owner[s])) + " (primary sphere " +
                 std::to_string(user_sphere(static_cast<std::uint32_t>(s))) + ")";
        });
      contact_.kernel = detail::prepared_kernel(law());
      if constexpr (has_neighbor_search) {
        rebuild_neighbors();
      } else {
        contact_.list_all_pairs(spheres_, bodies_, pair_of_bodies());
      }
      if constexpr (has_boundary) {
        // Without a neighbour list's skin, every sphere is a candidate of every plane.
        if (!walls_.listed()) walls_.rebuild(spheres_, bodies_.size(), std::numeric_limits<double>::infinity());
      }
      check_initial_overlaps();
    }
    if constexpr (has_long_range) lr_.start(bodies_.size(), !has_body_list);
    compute_forces();
    if constexpr (has_long_range) lr_.set_initial_energy();
    if constexpr (has_rotation_integrator) {
      rotation().initialize(rotation_batch(), dt_);
    }
    // The first drift's damping impulse, as at the end of every step.
    if constexpr (implicit_damping_possible)
      if (contact_.kernel.implicit_damping()) stiff_damping_step(true);
    initialized_ = true;
    ++stamp_;
  }

  /// Advances the scene by one time step: one team of threads for the whole step (a team costs
  /// about two barriers to start), each thread on its share of the bodies, with a barrier where a
  /// pass reads what another thread wrote (docs/design.md, "Threads").
  void step() {
    if (!initialized_) initialize();
    const int team = step_team();
    if (team > 1) plan_shares(team);
    bad_.assign(flag_kinds * static_cast<std::size_t>(team), 0);
    if constexpr (has_rotation_integrator) turning_.start(bodies_.size());
    team_.run(team, [&] { step_on_share(); });
    if (rebuild_pending_) {
      // The moves found the neighbour list stale: rebuilt between two teams, so that the rebuild
      // can run on threads of its own; then the rest of the step.
      rebuild_pending_ = false;
      if constexpr (has_contact_law && has_neighbor_search) rebuild_neighbors();
      team_.run(team, [&] { forces_and_kick_on_share(); });
    }
    if (any_flag(kicked_flag)) stop_non_finite();  // the second half kick's check
    if constexpr (implicit_damping_possible)
      if (contact_.kernel.implicit_damping()) stiff_damping_step();
    if constexpr (has_rotation_integrator) last_rotation_report_ = turning_.report(bodies_.size());
    time_ += dt_;
    ++step_count_;
    ++stamp_;
    if (step_count_ % check_interval == 0) run_checks();
  }

  void run(std::size_t steps) {
    for (std::size_t n = 0; n < steps; ++n) step();
  }

  double time() const noexcept { return time_; }          ///< [s]
  double time_step() const noexcept { return dt_; }       ///< [s]
  std::size_t step_count() const noexcept { return step_count_; }
  std::size_t body_count() const noexcept { return bodies_.size(); }
  /// The bodies, indexed as add_particle() numbered them. With BodyOrder::space_filling this is a
  /// copy in that order, refreshed at the first call after each step (O(N)); keep the reference
  /// for the loop, not the call per element.
  const BodyArrays& bodies() const {
    if (order_.empty()) return bodies_;
    refresh_user_view();
    return user_bodies_;
  }
  /// The primary spheres, body b's at b * spheres_per_body ... (add_particle() numbering).
  const SphereArrays& spheres() const {
    if (order_.empty()) return spheres_;
    refresh_user_view();
    return user_spheres_;
  }
  const RotationReport& last_rotation_report() const noexcept { return last_rotation_report_; }
  /// The stiff damping's solves so far (a law with stiff_damping; passes/stiff_damping.hpp):
  /// iterations per solve, the last residual. Kept in checkpoints.
  const StiffDampingReport& stiff_damping_report() const noexcept requires implicit_damping_possible {
    return stiff_.report();
  }
  const StiffDampingSolver& stiff_damping_solver() const noexcept requires implicit_damping_possible {
    return stiff_.settings;
  }
  /// How the stiff damping's impulses are solved (method, tolerance, iteration cap, relaxation);
  /// refused, naming the member, unless 0 < tolerance < 1, max_iterations >= 1 and
  /// 0 < relaxation < 2, and conjugate_gradient where the law clamps Eq. 5 (also checked by
  /// initialize(), for a law changed in between).
  void set_stiff_damping_solver(const StiffDampingSolver& s) requires implicit_damping_possible {
    if (!(s.tolerance > 0.0 && s.tolerance < 1.0))
      throw std::invalid_argument("grains: StiffDampingSolver::tolerance = " + std::to_string(s.tolerance) +
                                  " must lie in (0, 1): it is the largest impulse change, as a fraction of the "
                                  "network's largest impulse, at which a solve stops (default 1e-8)");
    if (s.max_iterations < 1)
      throw std::invalid_argument("grains: StiffDampingSolver::max_iterations must be at least 1");
    if (!(s.relaxation > 0.0 && s.relaxation < 2.0))
      throw std::invalid_argument("grains: StiffDampingSolver::relaxation = " + std::to_string(s.relaxation) +
                                  " must lie in (0, 2), where over-relaxed Gauss-Seidel converges (default 1.7)");
    if (s.method != StiffDampingSolver::Method::accelerated_gradient && s.method != StiffDampingSolver::Method::gauss_seidel &&
        s.method != StiffDampingSolver::Method::conjugate_gradient)
      throw std::invalid_argument("grains: StiffDampingSolver::method is none of accelerated_gradient, gauss_seidel "
                                  "and conjugate_gradient");
    if (const auto kernel = detail::prepared_kernel(law()); kernel.implicit_damping())
      detail::StiffDamping::check_method(s, kernel.clamps());
    stiff_.settings = s;
  }
  /// Sphere-sphere contacts at the last force evaluation.
  std::size_t contact_count() const noexcept {
    if constexpr (has_contact_law) return contact_.contacts;
    else return 0;
  }
  /// Sphere-wall contacts at the last force evaluation.
  std::size_t wall_contact_count() const noexcept {
    if constexpr (has_contact_law) return walls_.contacts();
    else return 0;
  }
  /// Neighbour-list rebuilds so far (the first build included).
  std::size_t rebuild_count() const noexcept { return rebuilds_; }

  /// Calls visit(const ContactView&) for every contact of the last force evaluation (sphere-sphere
  /// pairs, then sphere-wall contacts), with the force the step applied; the geometry is that of
  /// the current positions, which the evaluation used. Allocates nothing. Call after initialize().
  template <class Visit>
  void for_each_contact(Visit&& visit) const requires has_contact_law {
    require_initialized("for_each_contact");
    const auto& c = contact_;
    const auto& S = spheres_;
    const auto pairs = pair_list();
    c.for_each(pairs, [&](std::uint32_t a, std::uint32_t b, const Eigen::Vector3d& force) {
      const detail::ContactGeometry g = detail::sphere_pair_geometry(S, a, b);
      visit(ContactView{user_body(S.owner[a]), user_body(S.owner[b]), user_sphere(a), user_sphere(b), g.normal,
                        g.point, g.overlap, force});
    });
    if constexpr (has_boundary) {
      walls_.for_each([&](std::uint32_t s, std::uint32_t k, const Plane& pl, const Eigen::Vector3d& force) {
        const double overlap = S.radius[s] - pl.signed_distance(S.position(s));
        visit(ContactView{user_body(S.owner[s]), ContactView::no_body, user_sphere(s), k, pl.normal,
                          detail::wall_contact_point(S.position(s), pl.normal, S.radius[s], overlap), overlap,
                          force});
      });
    }
  }

  /// Writes the whole state to `file` (format: docs/checkpoint.md), atomically: a crash leaves
  /// the old file or the new one. A Simulation built with the same policies and parameters that
  /// loads it (load_checkpoint) steps on bit-identically to this one. Call after initialize().
  void save_checkpoint(const std::filesystem::path& file) const {
    save_checkpoint(file, [](checkpoint::Saver&) {});
  }
  /// The same with fields of the caller's own after the scene's: extra(archive) names them as a
  /// policy's checkpoint() does (a program's loop state: rows written, next output time, ...),
  /// and the same function given to load_checkpoint reads them back.
  template <class Extra>
  void save_checkpoint(const std::filesystem::path& file, Extra&& extra) const {
    require_initialized("save_checkpoint");
    checkpoint::Saver s;
    const_cast<Simulation*>(this)->checkpoint_fields(s);  // the Saver only reads
    s.section("caller");
    extra(s);
    checkpoint::write_file(file, s.payload());
  }
  /// Replaces this scene by the one saved in `file`: bodies, spheres, contacts and their
  /// histories, time, step count, energies, the neighbour lists and the rotation scheme's state.
  /// Call it on a Simulation built with the same policy types and parameters and no particles;
  /// the thread count stays this one's (results do not depend on it). A file from another scene
  /// type, another format version, with other parameters, cut off or corrupted is refused
  /// (CheckpointError, naming the first difference), and this Simulation is left as it was.
  void load_checkpoint(const std::filesystem::path& file) {
    load_checkpoint(file, [](checkpoint::Loader&) {});
  }
  /// The same, reading the caller's own fields with extra(archive) (see save_checkpoint); extra
  /// may have run when a file is refused after it.
  template <class Extra>
  void load_checkpoint(const std::filesystem::path& file, Extra&& extra) {
    if (initialized_ || bodies_.size() != 0)
      throw std::logic_error("grains::Simulation::load_checkpoint: call it on a Simulation that has no "
                             "particles and has not stepped (the checkpoint holds the whole scene)");
    const std::vector<char> payload = checkpoint::read_file(file);
    Simulation loaded = *this;
    checkpoint::Loader l(payload, "'" + file.string() + "'");
    loaded.checkpoint_fields(l);
    l.section("caller");
    extra(l);
    if (!l.finished()) l.fail("holds more than this scene type saves: it was written by another scene type");
    loaded.derive_after_load();
    *this = std::move(loaded);
  }

  /// The long-range force on body i at the last force evaluation [N] (world frame).
  Eigen::Vector3d long_range_force(std::size_t i) const requires has_long_range {
    require_initialized("long_range_force");
    if (i >= bodies_.size())
      throw std::out_of_range("grains::Simulation::long_range_force: body " + std::to_string(i) +
                              " does not exist (" + std::to_string(bodies_.size()) + " bodies)");
    const std::size_t b = order_.empty() ? i : rank_[i];
    return lr_.force(b);
  }

  /// Energies now. With contacts or a long-range potential the stored energies come from the last
  /// force evaluation, so call it after initialize() (or a step).
  EnergyReport energy() const {
    if constexpr (has_contact_law || has_long_range) require_initialized("energy");
    EnergyReport e;
    for (std::size_t i = 0; i < bodies_.size(); ++i) {
      e.kinetic_translation += 0.5 * bodies_.mass[i] *
          (bodies_.vx[i] * bodies_.vx[i] + bodies_.vy[i] * bodies_.vy[i] + bodies_.vz[i] * bodies_.vz[i]);
      e.kinetic_rotation += 0.5 * (bodies_.ix[i] * bodies_.wx[i] * bodies_.wx[i] +
                                   bodies_.iy[i] * bodies_.wy[i] * bodies_.wy[i] +
                                   bodies_.iz[i] * bodies_.wz[i] * bodies_.wz[i]);
    }
    for_each_field([&](const auto& f) { e.field_potential += f.potential_energy(bodies_); });
    if constexpr (has_contact_law) {
      e.elastic = contact_.elastic;
      e.dissipated_damping = contact_.damping;
      e.dissipated_friction = contact_.friction;
    }
    if constexpr (has_long_range) {
      e.long_range = lr_.energy();
      // V(t) - V(t0) = -W for a continuous potential; what is left is the jumps (plus the
      // trapezoid's O(dt^2) error of W).
      e.long_range_jumps = lr_.jumps();
    }
    return e;
  }

 private:
  using contact_law_type =
      typename detail::find_policy<detail::is_contact_law, detail::Absent, Policies...>::type;
  using long_range_type =
      typename detail::find_policy<detail::is_long_range, detail::Absent, Policies...>::type;
  using rotation_type = typename detail::find_policy<
      detail::is_rotation, std::conditional_t<uses_default_rotation, DefaultRotation, detail::Absent>,
      Policies...>::type;
  using neighbor_type =
      typename detail::find_policy<detail::is_neighbor, detail::Absent, Policies...>::type;
  using boundary_type =
      typename detail::find_policy<detail::is_boundary, detail::Absent, Policies...>::type;
  static constexpr bool has_body_list = has_neighbor_search && BodyNeighborSearch<neighbor_type>;
  using contact_state_type = std::conditional_t<has_contact_law,
      detail::ContactPass<contact_law_type>, detail::NoContactState>;
  using long_range_state_type =
      std::conditional_t<has_long_range, detail::LongRangePass<long_range_type>, detail::NoLongRangeState>;
  using History = typename detail::history_of<contact_law_type, has_contact_law>::type;
  /// True when each share turns its own bodies: isotropic bodies, or a rotation scheme that takes
  /// slices of the scene (then the shares start and end on slice boundaries).
  static constexpr bool turns_by_share = [] {
    if constexpr (!has_rotation_integrator) return true;
    else return SlicedRotation<rotation_type>;
  }();
  static constexpr std::size_t share_align = has_rotation_integrator && turns_by_share ? rotation_slice : 8;

  auto& rotation() {
    if constexpr (uses_default_rotation) return default_rotation_;
    else return std::get<rotation_type>(policies_);
  }
  const auto& rotation() const {
    if constexpr (uses_default_rotation) return default_rotation_;
    else return std::get<rotation_type>(policies_);
  }
  const auto& law() const { return std::get<contact_law_type>(policies_); }
  const auto& long_range() const { return std::get<long_range_type>(policies_); }
  auto& neighbors() { return std::get<neighbor_type>(policies_); }
  const auto& neighbors() const { return std::get<neighbor_type>(policies_); }
  const auto& boundary() const { return std::get<boundary_type>(policies_); }

  template <class P>
  static void validate_policy(const P& p) {
    if constexpr (Validated<P>) p.validate();
  }

  static void require_finite(const Eigen::Vector3d& v, const char* what, std::size_t b) {
    if (!v.allFinite())
      throw std::invalid_argument(std::string("grains::Simulation::add_particle: particle ") +
                                  std::to_string(b) + " has a non-finite " + what);
  }

  template <class F>
  void for_each_field(F&& f) const {
    ([&]<class P>(const P& p) {
      if constexpr (Field<P>) f(p);
    }(std::get<Policies>(policies_)), ...);
  }

  double checked_speed_or_estimate() const {
    if constexpr (has_contact_law) {
      if (initialized_) return contact_.checked_speed;
    }
    return expected_impact_speed();
  }

  double estimate_impact_speed() const {
    double v = 0.0;
    for (std::size_t i = 0; i < bodies_.size(); ++i)
      v = std::max(v, bodies_.velocity(i).norm() + bodies_.omega_world(i).norm() * max_reach_);
    double fall = 0.0;
    for_each_field([&](const auto& f) {
      if constexpr (UniformField<std::remove_cvref_t<decltype(f)>>) {
        const double g = f.acceleration.norm();
        if (g > 0.0) fall = std::max(fall, std::sqrt(2.0 * g * scene_extent_along(f.acceleration / g)));
      }
    });
    return 2.0 * v + fall;
  }

  double scene_extent_along(const Eigen::Vector3d& u) const {
    if constexpr (has_boundary) {
      if constexpr (BoxBoundary<boundary_type>)
        return std::abs(u.dot(boundary().upper - boundary().lower));
    }
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t s = 0; s < spheres_.size(); ++s) {
      const double p = u.dot(spheres_.position(s));
      lo = std::min(lo, p - spheres_.radius[s]);
      hi = std::max(hi, p + spheres_.radius[s]);
    }
    return hi > lo ? hi - lo : 0.0;
  }

  TimeStepLimit time_step_limit_at(double speed) const {
    TimeStepLimit limit;
    if constexpr (has_rotation_integrator) {
      limit = tighter(limit, rotation().time_step_limit(rotation_batch()));
    }
    if constexpr (has_contact_law) {
      if (bodies_.size() > 0) {
        if constexpr (has_materials) limit = tighter(limit, law().time_step_limit(contact_scale(speed), materials_in_use()));
        else limit = tighter(limit, law().time_step_limit(contact_scale(speed)));
        if (speed > 0.0) limit = tighter(limit, tunnelling_limit(speed, "at the impact speed"));
      }
    }
    if constexpr (has_long_range) {
      if (bodies_.size() > 0)
        limit = tighter(limit, long_range().time_step_limit(min_mass_, double(spheres_per_body)));
    }
    require_resolvable(limit, "grains::Simulation");
    return limit;
  }

  void check_time_step() const {
    if constexpr (has_contact_law) check_impact(checked_speed_or_estimate());
    const TimeStepLimit limit = time_step_limit();
    if (dt_ > limit.max_dt) throw UnsafeTimeStep(dt_, limit);
  }

  ContactScale contact_scale(double speed) const {
    return ContactScale{min_radius_, max_radius_, min_mass_, min_density_, speed, max_mass_};
  }
  /// The contact law's own limits on impacts (e.g. Hertz's small strain), where it states them.
  void check_impact(double speed) const {
    if constexpr (ImpactCheckedLaw<contact_law_type>) {
      if (bodies_.size() == 0) return;
      if constexpr (has_materials) law().check_impact(contact_scale(speed), materials_in_use());
      else law().check_impact(contact_scale(speed));
    }
  }
  /// [material] Materials::body where a body has it, | Materials::wall where it is the walls'
  /// (in a scene with walls).
  std::vector<std::uint8_t> materials_in_use() const requires has_materials {
    using L = contact_law_type;
    std::vector<std::uint8_t> used(law().size(), 0);
    for (const std::uint32_t m : material_)
      if (m < used.size()) used[m] |= L::body;
    if constexpr (has_boundary)
      if (law().wall_material < used.size()) used[law().wall_material] |= L::wall;
    return used;
  }
  /// Every body's material names one of the law's (the law may have changed since set_material).
  void check_materials() const requires has_materials {
    for (std::size_t b = 0; b < material_.size(); ++b)
      if (material_[b] >= law().size())
        throw std::invalid_argument("grains::Simulation::initialize: particle " +
                                    std::to_string(user_body(static_cast<std::uint32_t>(b))) + " has material " +
                                    std::to_string(material_[b]) + ", but the contact law has " +
                                    std::to_string(law().size()) + "; add it to Materials::materials or set_material "
                                    "another");
  }

  /// A body may move at most this fraction of the smallest sphere radius per step, so that no
  /// contact is stepped over (tunnelling) and none starts deeper than that.
  static constexpr double tunnelling_fraction = 0.1;
  TimeStepLimit tunnelling_limit(double speed, const std::string& where) const {
    std::ostringstream d;
    d.precision(4);
    d << where << " " << speed << " m/s, smallest sphere radius " << min_radius_ << " m";
    std::ostringstream t;
    t << "distance per step <= " << tunnelling_fraction << " x the smallest sphere radius (no tunnelling)";
    return {t.str(), tunnelling_fraction * min_radius_ / speed, d.str()};
  }
  /// The fastest body, when one moves more than tunnelling_fraction x the smallest radius in a
  /// step (a field's kick, a collision cascade): stopped with its speed and the safe step.
  [[noreturn]] void stop_too_fast() {
    ++stamp_;
    std::size_t fastest = 0;
    double v2 = -1.0;
    for (std::size_t i = 0; i < bodies_.size(); ++i) {
      const double w = bodies_.vx[i] * bodies_.vx[i] + bodies_.vy[i] * bodies_.vy[i] + bodies_.vz[i] * bodies_.vz[i];
      if (w > v2) {
        v2 = w;
        fastest = i;
      }
    }
    throw UnsafeTimeStep(dt_, tunnelling_limit(std::sqrt(v2), "particle " + std::to_string(user_body(
                                                                static_cast<std::uint32_t>(fastest))) +
                                                                " moves at step " + std::to_string(step_count_ + 1) +
                                                                " at"));
  }

  static std::string type_name(const char* mangled) {
#if defined(__GNUG__)
    int status = 0;
    char* d = abi::__cxa_demangle(mangled, nullptr, nullptr, &status);
    std::string out = status == 0 && d ? d : mangled;
    std::free(d);
    return out;
#else
    return mangled;
#endif
  }

  /// Every field of the state, named once for saving and loading (grains/io/checkpoint.hpp).
  template <class Archive>
  void checkpoint_fields(Archive& a) {
    a.section("grains::Simulation");
    const std::string scene = type_name(typeid(Simulation).name());
    a.param("scene", std::vector<char>(scene.begin(), scene.end()),
            "it was written by another scene type; resume it with the program (particle and policy "
            "types) that wrote it");
    a.state("time_step", dt_);
    a.state("time", time_);
    a.state("step_count", step_count_);
    a.state("rebuilds", rebuilds_);
    a.state("expected_speed", expected_speed_);
    a.state("body_order", body_order_);
    a.state("accept_overlaps", accept_overlaps_);
    for (double* v : {&min_radius_, &max_radius_, &min_mass_, &max_mass_, &min_density_, &max_reach_})
      a.state("extent", *v);
    for (std::size_t k = 0; k < BodyArrays::array_names.size(); ++k)
      a.state(BodyArrays::array_names[k], *bodies_.arrays()[k]);
    for (std::size_t k = 0; k < SphereArrays::double_array_names.size(); ++k)
      a.state(SphereArrays::double_array_names[k], *spheres_.double_arrays()[k]);
    a.state("owner", spheres_.owner);
    if constexpr (has_materials) a.state("material", material_);
    a.state("order", order_);  // rank_, its inverse, follows on load
    a.state("rotation_report", last_rotation_report_);
    if constexpr (has_contact_law) {
      auto& c = contact_;
      a.section("contacts");
      a.state("own_pairs", c.own_pairs);
      a.state("keys", c.keys);
      a.state("history", c.history);
      a.state("active", c.active);
      a.state("force", c.force);
      walls_.checkpoint(a);
      for (double* v : {&c.elastic, &c.damping, &c.friction, &c.checked_speed}) a.state("energy", *v);
      a.state("contacts", c.contacts);
      walls_.checkpoint_count(a);
      if constexpr (implicit_damping_possible) stiff_.checkpoint(a);
    }
    if constexpr (has_long_range) {
      a.section("long range");
      lr_.checkpoint(a);
    }
    auto policy = [&]<class P>(P& p) {
      a.section(type_name(typeid(P).name()));
      if constexpr (Checkpointable<P, Archive>) {
        p.checkpoint(a);
      } else {
        static_assert(detail::always_false<P>, "grains::Simulation checkpoints: this policy names no "
                      "fields; give it template <class Archive> void checkpoint(Archive& a) naming its "
                      "parameters (a.param) and its state (a.state), see docs/checkpoint.md");
      }
    };
    std::apply([&](auto&... p) { (policy(p), ...); }, policies_);
    if constexpr (uses_default_rotation) policy(default_rotation_);
  }

  /// What load_checkpoint does not read because it follows from what it read.
  void derive_after_load() {
    rank_from_order();
    if constexpr (has_contact_law) {
      if constexpr (has_boundary) {
        walls_.set_planes(boundary().planes());  // its parameters were compared on load
        walls_.regroup(spheres_, bodies_.size());
      }
      contact_.kernel = detail::prepared_kernel(law());
      contact_.pair_constants(spheres_, bodies_, pair_of_bodies());
    }
    if constexpr (has_long_range) lr_.list_changed();
    initialized_ = true;
    ++stamp_;
  }

  /// What reads the last force evaluation needs one.
  void require_initialized(const char* where) const {
    if (!initialized_)
      throw std::logic_error(std::string("grains::Simulation::") + where + ": call initialize() "
                             "(or step()) first; it reads the last force evaluation (contact and "
                             "long-range forces and energies)");
  }

  /// A faster impact than the step was checked for: check again at that speed.
  void recheck_speed(double speed) {
    if constexpr (has_contact_law) {
      check_impact(speed);
      const TimeStepLimit limit = time_step_limit_at(speed);
      if (dt_ > limit.max_dt) throw UnsafeTimeStep(dt_, limit);
      contact_.checked_speed = speed;
    }
  }

  /// The impact-speed check at contact onset tolerates impacts this much faster than the step was
  /// checked for (a 10 % faster impact shortens the Hertz contact by 2 %).
  static constexpr double speed_tolerance = 1.1;

  // Impact speeds are checked exactly where they happen (at each contact's first step), finite
  // values in every kick and drift; here only the rotation limit, and the angular velocities.
  void run_checks() {
    std::uint64_t any = 0;
    for (std::size_t i = 0; i < bodies_.size(); ++i) any |= detail::non_finite(bodies_.wx[i] + bodies_.wy[i] + bodies_.wz[i]);
    if (any) stop_non_finite();
    if constexpr (has_rotation_integrator) {
      const TimeStepLimit limit = rotation().time_step_limit(rotation_batch());
      if (dt_ > limit.max_dt) throw UnsafeTimeStep(dt_, limit);
    }
  }

  /// Slices of rotation_slice bodies for a scheme that says it accepts them (accepts_slices: it
  /// keeps no per-body state, or reads it at RotationBatch::first); one slice of all otherwise.
  /// The rotation pass's pre_force (pre) or post_force and world omega (!pre) for bodies
  /// [first, last) (detail::RotationPass::turn).
  void turn(bool pre, std::size_t first, std::size_t last) { turning_.turn(rotation(), pre, first, last, bodies_, dt_); }
  /// The threads of a step's team: at least set_min_bodies_per_thread() bodies each.
  int step_team() const {
    return parallel::team_for(threads_, bodies_.size(), std::max(share_align, share_bodies_));
  }
  /// The two kinds of work a step splits among its threads, each with its own shares: the
  /// per-body passes (kicks, turns, drift, sphere placement, the bodies' gathers) and the pieces
  /// that belong to bodies (touch-test chunks, contact blocks, long-range blocks).
  enum Work : std::size_t { body_work = 0, contact_work = 1 };
  /// The shares of a team of `team` threads (parallel::SharePlan): equal work, not equal bodies.
  /// Each body weighs what its passes cost on one thread, in units of 0.5 ns measured with
  /// bench_step (docs/performance.md): per-body passes 46, and 5 per touching contact it owns as
  /// sphere i (its gather); contact pieces 1 per listed pair and 28 per touching contact it owns
  /// as sphere i, 7 per listed long-range pair it owns as body i. Weighed again when a list
  /// changes (with the contacts touching then), and every balance_interval steps the threads'
  /// measured times correct the weights. The two kinds are split apart because the same bodies
  /// cost differently in each (measured: the first half of a 30 000-triplet bed's arrays was the
  /// slower half for contacts and the faster for the per-body passes). Which thread runs what
  /// never changes a result.
  void plan_shares(int team) {
    const std::size_t nb = bodies_.size();
    bool replan = plans_[0].bounds().size() != static_cast<std::size_t>(team) + 1;
    if (shares_stale_ || plans_[0].bodies() != nb) {
      // Touching contacts each body owns as sphere i, counted once for both plans.
      auto& touching = share_touching_;
      touching.assign(nb, 0);
      if constexpr (has_contact_law) {
        const auto& c = contact_;
        if (c.i_first.size() == nb + 1 && c.active.size() >= c.i_first[nb])
          for (std::size_t b = 0; b < nb; ++b)
            for (std::uint32_t p = c.i_first[b]; p < c.i_first[b + 1]; ++p) touching[b] += c.active[p];
      }
      plans_[body_work].weigh(nb, [&](std::size_t b) { return 46 + 5 * std::uint64_t{touching[b]}; });
      plans_[contact_work].weigh(nb, [&](std::size_t b) {
        std::uint64_t w = 28 * std::uint64_t{touching[b]};
        if constexpr (has_contact_law) {
          if (contact_.i_first.size() == nb + 1) w += contact_.i_first[b + 1] - contact_.i_first[b];
        }
        if constexpr (has_long_range) {
          w += 7 * lr_.pairs_of(b, nb);
        }
        return w + 1;
      });
      shares_stale_ = false;
      replan = true;
    } else if (!replan && ++steps_since_balance_ >= balance_interval) {
      for (std::size_t k : {body_work, contact_work}) plans_[k].measured(team_.take_busy(k));
      replan = true;
    }
    if (replan) {
      for (std::size_t k : {body_work, contact_work}) {
        plans_[k].plan(team, share_align);
        team_.take_busy(k);  // measured from here on under the new shares
      }
      steps_since_balance_ = 0;
    }
  }
  /// Steps between corrections of the shares by the threads' measured times.
  static constexpr std::size_t balance_interval = 16;
  /// f(first, last, thread) for this thread's share of the bodies for work of `kind` inside a
  /// step's team (timed); outside one, for every share on a team of its own (threads_).
  template <class F>
  void for_shares(F&& f, Work kind = body_work) {
    if (team_.active()) {
      const auto t = static_cast<std::size_t>(parallel::seat.thread);
      const auto& bounds = plans_[kind].bounds();
      const std::size_t first = bounds[t], last = bounds[t + 1];
      if (first < last) team_.timed(kind, [&] { f(first, last, parallel::seat.thread); });
      return;
    }
    parallel::for_ranges(threads_, bodies_.size(), share_align, share_bodies_, std::forward<F>(f));
  }
  /// Owner computes: f(first, last, thread) for the pieces of work that belong to this thread's
  /// bodies (contact blocks to the body of their first contact, chunks of a pair list to the body
  /// of their first pair). `first_piece(b)` is the first piece that belongs to a body >= b:
  /// monotone, 0 at b = 0, the number of pieces at the body count. The pieces never depend on the
  /// thread count, only which thread runs them.
  template <class FirstPiece, class F>
  void for_owned(FirstPiece&& first_piece, F&& f) {
    for_shares(
        [&](std::size_t b, std::size_t e, int thread) {
          const std::size_t p0 = first_piece(b), p1 = first_piece(e);
          if (p0 < p1) f(p0, p1, thread);
        },
        contact_work);
  }

  RotationBatch rotation_batch() const { return detail::rotation_batch(bodies_); }

  /// Stores the bodies along the space-filling curve (before anything per body or per contact
  /// exists beside them); order_[k] is the add_particle() index of stored body k, rank_ its inverse.
  void sort_bodies() {
    order_ = space_filling_order(bodies_);
    bool identity = true;
    for (std::size_t k = 0; k < order_.size(); ++k) identity = identity && order_[k] == k;
    if (identity) {
      order_.clear();
      return;
    }
    reorder_bodies(bodies_, spheres_, order_, spheres_per_body);
    if constexpr (has_materials) {
      std::vector<std::uint32_t> sorted(order_.size());
      for (std::size_t k = 0; k < order_.size(); ++k) sorted[k] = material_[order_[k]];
      material_.swap(sorted);
    }
    rank_from_order();
  }
  void rank_from_order() {
    rank_.resize(order_.size());
    for (std::size_t k = 0; k < order_.size(); ++k) rank_[order_[k]] = static_cast<std::uint32_t>(k);
  }
  std::uint32_t user_body(std::uint32_t b) const { return order_.empty() ? b : order_[b]; }
  std::uint32_t user_sphere(std::uint32_t s) const {
    constexpr auto N = static_cast<std::uint32_t>(spheres_per_body);
    return order_.empty() ? s : order_[s / N] * N + s % N;
  }
  void refresh_user_view() const {
    if (user_view_stamp_ == stamp_) return;
    user_order(bodies_, spheres_, order_, spheres_per_body, user_bodies_, user_spheres_);
    user_view_stamp_ = stamp_;
  }

  /// One step on this thread's share of the bodies (or all of them alone): (1) kick, turn,
  /// drift, place the spheres and clear the forces, body by body, without a wait; (2) the forces
  /// (forces_on_share); (3) the second kick and turn. A non-finite or too fast body stops its
  /// share at once and the step at the next wait, before any other thread reads it.
  void step_on_share() {
    const double h = 0.5 * dt_;
    // With contacts, a body may move at most tunnelling_fraction x the smallest radius per step.
    const double reach = has_contact_law ? tunnelling_fraction * min_radius_ : std::numeric_limits<double>::infinity();
    const double fast2 = reach * reach / (dt_ * dt_);
    const auto move = [&](std::size_t b, std::size_t e, int t) {
      unsigned char& moved = flag(moved_flag, t);
      moved = detail::drift_range(bodies_, b, e, dt_, fast2);
      if (moved) return;
      place_spheres(b, e);
      if constexpr (has_rotation_integrator) detail::update_world_omega(bodies_, b, e);
      bodies_.clear_forces(b, e);
      add_fields(true, b, e);
      if constexpr (has_contact_law && has_neighbor_search) {
        if constexpr (shares_test_skin)
          flag(stale_flag, t) = neighbors().needs_rebuild(spheres_, b * spheres_per_body, e * spheres_per_body);
      }
    };
    for_shares([&](std::size_t b, std::size_t e, int t) {
      unsigned char& kicked = flag(kicked_flag, t);
      kicked = detail::kick_range(bodies_, b, e, h);  // with the check of every step (it reads the forces anyway)
      if (kicked) return;
      if constexpr (!has_rotation_integrator) {
        rot::isotropic_kick_drift(bodies_, h, dt_, b, e);
      } else if constexpr (turns_by_share) {
        turn(true, b, e);
      } else {
        return;  // the scheme takes the whole scene at once, below
      }
      move(b, e, t);
    });
    if constexpr (!turns_by_share) {
      team_.sync();
      if (stop_on_flags()) return;
      team_.once([&] { turn(true, 0, bodies_.size()); });
      for_shares(move);
    }
    team_.sync();
    if (stop_on_flags()) return;
    if constexpr (shares_test_skin) {
      if (any_flag(stale_flag)) {
        if (parallel::seat.thread == 0) rebuild_pending_ = true;
        return;  // every thread alike; step() rebuilds (on threads of its own) and goes on
      }
    }
    forces_and_kick_on_share();
  }
  /// The rest of a step after the moves: the forces, the second kick and turn.
  void forces_and_kick_on_share() {
    const double h = 0.5 * dt_;
    forces_on_share(true);
    if (team_.failed()) return;
    for_shares([&](std::size_t b, std::size_t e, int t) {
      unsigned char& kicked = flag(kicked_flag, t);
      kicked = detail::kick_range(bodies_, b, e, h);
      if (kicked) return;
      if constexpr (!has_rotation_integrator) {
        // Torques changed the world omega; keep the body-frame copy in step.
        if constexpr (has_contact_law) rot::isotropic_kick_sync(bodies_, h, b, e);
        else rot::isotropic_kick(bodies_, h, b, e);
      } else if constexpr (turns_by_share) {
        turn(false, b, e);
      }
    });
    if constexpr (has_rotation_integrator && !turns_by_share) {
      team_.sync();
      if (stop_on_flags()) return;
      team_.once([&] { turn(false, 0, bodies_.size()); });
    }
  }
  /// The fields' forces on bodies [b, e): with by_share, only the fields that offer a ranged
  /// add_forces (each thread its own share, in the moves); else only the others (on one thread,
  /// for every body).
  void add_fields(bool by_share, std::size_t b, std::size_t e) {
    std::apply([&](auto&... p) {
      ([&]<class P>(P& policy) {
        if constexpr (Field<P>) {
          if constexpr (RangedField<P>) {
            if (by_share) policy.add_forces(bodies_, b, e);
          } else {
            if (!by_share) policy.add_forces(bodies_);
          }
        }
      }(p), ...);
    }, policies_);
  }
  /// What the passes of a step flag, per thread (bad_): a kick's non-finite body; a drift's
  /// non-finite (1) or too fast (2) body; a share's spheres past half the Verlet skin.
  enum Flag : std::size_t { kicked_flag = 0, moved_flag = 1, stale_flag = 2, flag_kinds = 3 };
  unsigned char& flag(Flag f, int thread) {
    return bad_[f * (bad_.size() / flag_kinds) + static_cast<std::size_t>(thread)];
  }
  /// The flags of one kind OR-ed over the threads (read after a wait).
  unsigned any_flag(Flag f) const {
    const std::size_t T = bad_.size() / flag_kinds;
    unsigned any = 0;
    for (std::size_t t = 0; t < T; ++t) any |= bad_[f * T + t];
    return any;
  }
  /// True when each share tests its own spheres against the Verlet skin (a neighbour search with a
  /// ranged needs_rebuild); else the whole list is tested in the serial part.
  static constexpr bool shares_test_skin = [] {
    if constexpr (has_contact_law && has_neighbor_search)
      return ShareCheckedNeighborSearch<neighbor_type>;
    else return false;
  }();
  /// After a wait, on every thread alike: whether a kick or drift so far flagged a body; if so the
  /// step stops (the error named on one thread, rethrown after the team).
  bool stop_on_flags() {
    const unsigned kicked = any_flag(kicked_flag), moved = any_flag(moved_flag);
    if (!kicked && !moved) return false;
    team_.once([&] {
      if (kicked || (moved & 1)) stop_non_finite();
      stop_too_fast();
    });
    return true;
  }
  /// The first body whose force, torque, velocity, position or angular velocity is not finite,
  /// named with the quantity, the step and the time (detail::non_finite_message).
  [[noreturn]] void stop_non_finite() {
    ++stamp_;  // bodies() shows the state as it is now
    const std::string m = detail::non_finite_message(
        bodies_, [&](std::size_t i) { return user_body(static_cast<std::uint32_t>(i)); }, step_count_ + 1, time_, dt_);
    if (!m.empty()) throw NonFiniteState(m);
    throw NonFiniteState("grains::Simulation: a non-finite value appeared at step " +
                         std::to_string(step_count_ + 1) + " but was gone when looked for");
  }



  /// Primary-sphere world positions of bodies [first, last) from their (x, q).
  void place_spheres(std::size_t first, std::size_t last) {
    constexpr std::size_t N = spheres_per_body;
    const BodyArrays& B = bodies_;
    const double *q0 = B.q0.data(), *q1 = B.q1.data(), *q2 = B.q2.data(), *q3 = B.q3.data();
    const double *x = B.x.data(), *y = B.y.data(), *z = B.z.data();
    const double *bx = spheres_.bx.data(), *by = spheres_.by.data(), *bz = spheres_.bz.data();
    double *sx = spheres_.x.data(), *sy = spheres_.y.data(), *sz = spheres_.z.data();
    GRAINS_VECTORIZE_LOOP
    for (std::size_t b = first; b < last; ++b) {
      const rot::Quat q{q0[b], q1[b], q2[b], q3[b]};
      for (std::size_t k = 0; k < N; ++k) {
        const std::size_t s = b * N + k;
        const rot::Vec3 p = rot::rotate(q, {bx[s], by[s], bz[s]});
        sx[s] = x[b] + p.x;
        sy[s] = y[b] + p.y;
        sz[s] = z[b] + p.z;
      }
    }
  }
  /// Every sphere, and the world angular velocities the contacts use.
  void place_spheres() {
    // One team for both passes (each body's spheres, then its world omega).
    for_shares([&](std::size_t b, std::size_t e, int) {
      place_spheres(b, e);
      if constexpr (has_rotation_integrator) detail::update_world_omega(bodies_, b, e);
    });
  }

  /// The forces at t0 (initialize), outside a step.
  void compute_forces() {
    bodies_.clear_forces();
    add_fields(true, 0, bodies_.size());
    forces_on_share(false);
  }
  /// The forces at the new positions, the bodies' forces already zero, on this thread's share of
  /// a step's team (or alone): a serial part (the fields, the long-range work so far, the lists'
  /// rebuilds, the sizes); the touch test and the blocks of the contact law and of the long-range
  /// potential, each thread running those of its bodies; a serial part again (the energies in
  /// block order, the walls); then each body sums its own contacts and pairs.
  void forces_on_share(bool in_step) {
    team_.once([&] {
      if constexpr (has_long_range) {
        if (in_step) lr_.add_work_half(bodies_, dt_);
      }
      add_fields(false, 0, bodies_.size());
      if constexpr (has_contact_law) {
        if constexpr (has_neighbor_search) {
          // In a step the shares tested their spheres already (shares_test_skin; step() rebuilt).
          if (!(in_step && shares_test_skin) && neighbors().needs_rebuild(spheres_)) rebuild_neighbors();
        }
        contact_.prepare(pair_list().size());
      }
      if constexpr (has_long_range) lr_.prepare(body_pair_list(), bodies_.size());
    });
    if (team_.failed()) return;
    std::size_t n = 0;
    if constexpr (has_contact_law) n = sphere_blocks_on_share();
    if constexpr (has_long_range) {
      // A block belongs to the body of its first pair: each thread runs its bodies' blocks.
      const auto pairs = current_body_pairs();
      for_owned([&](std::size_t b) { return lr_.first_block(b); },
                [&](std::size_t k0, std::size_t k1, int) {
                  lr_.evaluate_blocks(k0, k1, pairs, long_range(), double(spheres_per_body), bodies_);
                });
    }
    team_.sync();
    team_.once([&] {
      if constexpr (has_contact_law) {
        auto& c = contact_;
        double elastic = 0.0, damping = 0.0, friction = 0.0;
        check_first_impacts(c.add_energies(n, elastic, damping, friction));
        c.elastic = elastic;
        c.damping += damping;
        c.friction += friction;
        c.contacts = n;
        if constexpr (has_boundary) {
          elastic = damping = friction = 0.0;
          check_first_impacts(walls_.add_energies(block_size, elastic, damping, friction));
          c.elastic += elastic;
          c.damping += damping;
          c.friction += friction;
        }
      }
      if constexpr (has_long_range) lr_.sum_energy();
    });
    if (team_.failed()) return;
    if constexpr (has_contact_law) {
      std::size_t walls = 0;
      if constexpr (has_boundary) walls = walls_.contacts();
      if (n + walls > 0)
        for_shares([&](std::size_t b0, std::size_t b1, int) {
          contact_.gather(b0, b1, n, bodies_, [&](std::size_t I) {
            if constexpr (has_boundary) walls_.gather(I, bodies_);
          });
        });
    }
    if constexpr (has_long_range) {
      for_shares([&](std::size_t b0, std::size_t b1, int) { lr_.gather(b0, b1, bodies_); });
      if (in_step) {
        team_.sync();
        team_.once([&] { lr_.add_work_half(bodies_, dt_); });
      }
    }
  }

  // ---- contacts -------------------------------------------------------------------------------

  std::span<const SpherePair> pair_list() const {
    if constexpr (has_neighbor_search) return neighbors().pairs();
    else return contact_.own_pairs;
  }

  /// Rebuilds the sphere list and carries the history of every live contact over: both lists are
  /// sorted by (i, j), so one merge pass pairs old and new entries (no hashing).
  void rebuild_neighbors() {
    contact_.save_live();
    if constexpr (ThreadedNeighborSearch<neighbor_type>) neighbors().set_threads(threads_);
    neighbors().rebuild(spheres_, 0.0);
    ++rebuilds_;
    shares_stale_ = true;
    if constexpr (has_boundary) {
      if constexpr (SkinnedNeighborSearch<neighbor_type>) walls_.rebuild(spheres_, bodies_.size(), neighbors().skin());
    }
    contact_.relist(neighbors().pairs(), spheres_, bodies_, pair_of_bodies());
  }
  /// The material pair of bodies I and J (grains::Materials; 0 for a law of one material).
  auto pair_of_bodies() const {
    return [this](std::uint32_t I, std::uint32_t J) -> std::uint32_t {
      if constexpr (has_materials) return contact_.kernel.pair(material_[I], material_[J]);
      else return (void)I, (void)J, 0u;
    };
  }

  /// Spheres of two bodies may not overlap at the start; with accept_initial_overlaps(true) they
  /// may, but not at one point (centre distance within 1e-9 of the sum of radii of zero): no
  /// contact normal exists there.
  void check_initial_overlaps() const {
    constexpr double coincident = 1e-9;  // of the sum of radii
    for (const SpherePair& p : pair_list()) {
      const double d = (spheres_.position(p.i) - spheres_.position(p.j)).norm();
      const double r = spheres_.radius[p.i] + spheres_.radius[p.j];
      const bool at_one_point = d <= coincident * r;
      if (d < r && (!accept_overlaps_ || at_one_point)) {
        std::ostringstream os;
        os.precision(6);
        auto u = user_body(spheres_.owner[p.i]), w = user_body(spheres_.owner[p.j]);
        if (w < u) std::swap(u, w);
        os << "grains::Simulation::initialize: particles " << u << " and " << w << (at_one_point ? " have coincident primary spheres " : " overlap at the start (primary spheres ")
           << user_sphere(p.i) << " and " << user_sphere(p.j) << ": centre distance " << d << " m";
        if (at_one_point)
          os << ", sum of radii " << r << " m): no contact normal exists there; move one (accept_initial_overlaps "
                "takes overlaps, not spheres at one point)";
        else
          os << " < sum of radii " << r << " m); place particles without overlap";
        throw std::invalid_argument(os.str());
      }
    }
  }

  /// A first impact faster than the step was checked for: checked again (recheck_speed).
  void check_first_impacts(double fastest) {
    if (fastest > speed_tolerance * contact_.checked_speed) recheck_speed(fastest);
  }

  static constexpr std::size_t block_size = detail::ContactPass<contact_law_type>::block_size;

  /// Sphere-sphere contacts on this thread's share, in passes none of which writes what another
  /// reads: (1) the listed pairs that touch, in list order (a branch-free test per chunk of the
  /// list, then the chunks' touching pairs placed at their offsets); (2) blocks of 64 touching
  /// pairs through the law (contact/contact_block.hpp), each contact writing its own force and
  /// torques; then (forces_on_share) each body sums its own contacts in list order (as sphere i's
  /// owner, then as sphere j's). Energies are summed per block, then over blocks in order. So the
  /// result is the same for any thread count. The history of a contact that ended is left as it
  /// was and ignored: a contact that starts gets History{}. Returns the touching count.
  std::size_t sphere_blocks_on_share() {
    auto& c = contact_;
    const auto pairs = pair_list();
    const std::size_t chunks = c.chunks(pairs.size());
    // A chunk belongs to the body of its first pair's sphere i.
    const auto first_chunk = [&](std::size_t b) { return c.first_chunk(b); };
    for_owned(first_chunk, [&](std::size_t q0, std::size_t q1, int) {
      for (std::size_t q = q0; q < q1; ++q) c.chunk_touching[q + 1] = c.touch_test(q, pairs, spheres_);
    });
    if constexpr (has_boundary) for_wall_pieces(walls_.pieces(), [&](std::size_t q) { walls_.touch_test(q, spheres_); });
    team_.sync();
    team_.once([&] {
      if constexpr (has_boundary) walls_.count(block_size);
      c.count(threads_);
    });
    const std::size_t n = c.chunk_touching[chunks];
    for_owned(first_chunk, [&](std::size_t q0, std::size_t q1, int) {
      for (std::size_t q = q0; q < q1; ++q) c.list_touching(q);
    });
    if constexpr (has_boundary) for_wall_pieces(walls_.pieces(), [&](std::size_t q) { walls_.list_touching(q); });
    team_.sync();
    // A block belongs to the body of its first contact's sphere i.
    for_owned([&](std::size_t b) { return c.first_block(b, n); },
              [&](std::size_t b0, std::size_t b1, int thread) {
                for (std::size_t bi = b0; bi < b1; ++bi)
                  c.block_of(bi, n, c.block[static_cast<std::size_t>(thread)], pairs, spheres_, bodies_, dt_);
              });
    if constexpr (has_boundary) {
      for_wall_pieces((walls_.contacts() + block_size - 1) / block_size, [&](std::size_t bi) {
        walls_.block(bi, block_size, spheres_, bodies_, c.kernel, c.block[static_cast<std::size_t>(parallel::seat.thread)],
                     dt_, [this](std::uint32_t I) {
                       if constexpr (has_materials) return contact_.kernel.wall_pair(material_[I]);
                       else return 0u;
                     });
      });
    }
    return n;
  }

  /// The wall pass's pieces run split evenly among the threads (walls are a small part of the
  /// work; passes/wall_pass.hpp).
  /// f(k) for k in this thread's even share of [0, pieces) (all of them alone).
  template <class F>
  void for_wall_pieces(std::size_t pieces, F&& f) {
    const auto s = parallel::share(pieces, 1, static_cast<std::size_t>(parallel::seat.thread),
                                   static_cast<std::size_t>(parallel::seat.team));
    for (std::size_t k = s.first; k < s.last; ++k) f(k);
  }
  // ---- stiff damping ---------------------------------------------------------------------------

  /// The implicit normal damping of the next step (passes/stiff_damping.hpp), at the end of this
  /// one: the contacts of the last force evaluation (sphere pairs in list order, then walls), their
  /// dashpots at t + dt, one backward-Euler impulse each over a step on the velocities the next
  /// drift would move with (v + F dt / 2m, and the rotation scheme's half-step rate), so that the
  /// bodies move at the over-damped creep speed F / c; the impulses added to the bodies' velocities
  /// now (the next half kick carries them into the drift), the work counted as damping, and each
  /// contact's damping force (impulse / dt) kept in its history and its reported force.
  void stiff_damping_step(bool at_start = false) requires implicit_damping_possible {
    auto& c = contact_;
    BodyArrays& B = bodies_;
    const SphereArrays& S = spheres_;
    const auto pairs = pair_list();
    auto& sd = stiff_;
    sd.clear();
    for (std::size_t k = 0; k < c.contacts; ++k) {
      const std::uint32_t p = c.touching[k], a = pairs[p].i, b = pairs[p].j;
      const detail::ContactGeometry g = detail::sphere_pair_geometry(S, a, b);
      const std::uint32_t I = S.owner[a], J = S.owner[b];
      std::uint32_t pair = 0;
      if constexpr (has_materials) pair = c.pair_of[p];
      const auto [elastic, damping] = c.kernel.elastic_and_damping(g.overlap, c.reff[p], c.meff[p], pair);
      sd.add({I, J, g.normal, g.point - B.position(I), g.point - B.position(J), damping, elastic,
              c.history[p].damping * dt_});
    }
    if constexpr (has_boundary)
      walls_.for_each_live([&](std::uint32_t s, const Plane& pl, const History& hist, const Eigen::Vector3d&) {
        const double overlap = S.radius[s] - pl.signed_distance(S.position(s));
        const std::uint32_t I = S.owner[s];
        std::uint32_t pair = 0;
        if constexpr (has_materials) pair = c.kernel.wall_pair(material_[I]);
        const auto [elastic, damping] = c.kernel.elastic_and_damping(overlap, S.radius[s], B.mass[I], pair);
        const Eigen::Vector3d point = detail::wall_contact_point(S.position(s), pl.normal, S.radius[s], overlap);
        sd.add({I, detail::StiffDamping::no_body, pl.normal, point - B.position(I), Eigen::Vector3d::Zero(), damping,
                elastic, hist.damping * dt_});
      });
    if (sd.size() == 0) return;
    const std::size_t nb = B.size();
    stiff_v_.resize(nb);
    stiff_v0_.resize(nb);
    stiff_w_.resize(nb);
    stiff_w0_.resize(nb);
    stiff_vd_.resize(nb);
    stiff_wd_.resize(nb);
    auto inv_inertia = [&](std::uint32_t i) -> Eigen::Matrix3d {
      const Eigen::Matrix3d R = B.orientation(i).toRotationMatrix();
      return R * B.principal_moments(i).cwiseInverse().asDiagonal() * R.transpose();
    };
    const double h = 0.5 * dt_;
    for (std::size_t i = 0; i < nb; ++i) {
      stiff_v0_[i] = B.velocity(i) + (h * B.inv_mass[i]) * B.force(i);
      stiff_v_[i] = stiff_v0_[i];
      if constexpr (has_rotation_integrator) {
        if constexpr (ImpulseAcceptingRotation<rotation_type>)
          stiff_w0_[i] = B.orientation(i) * rotation().half_step_omega(B, i);
      } else {
        stiff_w0_[i] = B.omega_world(i) + (h / B.ix[i]) * B.torque(i);
      }
      stiff_w_[i] = stiff_w0_[i];
      // The drift that just ended moved with these (a full kick back; the rotation scheme's
      // gyroscopic change of the rate neglected there, in the energy count only); at the start,
      // where no drift was, the velocities themselves.
      const double back = at_start ? h : dt_;
      stiff_vd_[i] = stiff_v_[i] - (back * B.inv_mass[i]) * B.force(i);
      const Eigen::Quaterniond q = B.orientation(i);
      stiff_wd_[i] = stiff_w0_[i] - back * (q * (B.principal_moments(i).cwiseInverse().asDiagonal() * (q.conjugate() * B.torque(i))));
    }
    // Conjugate gradients run on a team with at least set_min_bodies_per_thread() contacts per
    // thread (the same bits for any team); the other solves on one thread.
    c.damping += sd.solve(stiff_v_, stiff_w_, stiff_vd_, stiff_wd_, B.inv_mass.data(), inv_inertia, dt_, c.kernel.clamps(),
                          threads_, share_bodies_);
    for (std::size_t i = 0; i < nb; ++i) {  // bodies without a contact are left exactly as they were
      const Eigen::Vector3d dv = stiff_v_[i] - stiff_v0_[i];
      if (!dv.isZero(0.0)) B.set_velocity(i, B.velocity(i) + dv);
      const Eigen::Vector3d dw = stiff_w_[i] - stiff_w0_[i];
      if (dw.isZero(0.0)) continue;
      const Eigen::Vector3d dwb = B.orientation(i).conjugate() * dw;
      if constexpr (has_rotation_integrator) {
        if constexpr (ImpulseAcceptingRotation<rotation_type>)
          rotation().add_angular_velocity(B, i, dwb.x(), dwb.y(), dwb.z());
      } else {
        B.set_omega_world(i, B.omega_world(i) + dw);
        B.set_omega_body(i, B.omega_body(i) + dwb);
      }
    }
    // Each contact's damping force, for its history (the next step's Coulomb limit) and for
    // for_each_contact.
    std::size_t k = 0;
    for (; k < c.contacts; ++k) {
      const std::uint32_t p = c.touching[k];
      const double f = sd.impulse(k) / dt_;
      c.history[p].damping = f;
      c.force[p] += f * sd.normal(k);
    }
    if constexpr (has_boundary)
      walls_.for_each_live([&](std::uint32_t, const Plane& pl, History& h, Eigen::Vector3d& force) {
        const double f = sd.impulse(k++) / dt_;
        h.damping = f;
        force += f * pl.normal;
      });
  }

  // ---- long range -----------------------------------------------------------------------------

  auto body_pair_list() {
    if constexpr (has_body_list) {
      auto& nb = neighbors();
      if (nb.bodies_need_rebuild(bodies_)) {
        nb.rebuild_bodies(bodies_, long_range().cutoff());
        lr_.list_changed();
        shares_stale_ = true;
      }
      return std::span(nb.body_pairs());
    } else {
      return lr_.own_pairs();
    }
  }

  /// The body-pair list as it is (body_pair_list() rebuilds it first when needed).
  auto current_body_pairs() const {
    if constexpr (has_body_list) return std::span(neighbors().body_pairs());
    else return lr_.own_pairs();
  }
  std::tuple<Policies...> policies_;
  [[no_unique_address]] std::conditional_t<uses_default_rotation, DefaultRotation, detail::Absent>
      default_rotation_{};
  BodyArrays bodies_;
  SphereArrays spheres_;
  [[no_unique_address]] contact_state_type contact_;
  /// The implicit damping's solve and its scratch (passes/stiff_damping.hpp).
  [[no_unique_address]] std::conditional_t<implicit_damping_possible, detail::StiffDamping, detail::NoContactState> stiff_;
  std::vector<Eigen::Vector3d> stiff_v_, stiff_v0_, stiff_w_, stiff_w0_, stiff_vd_, stiff_wd_;  ///< [body] of the solve
  /// The sphere-wall contacts (empty without walls; passes/wall_pass.hpp).
  [[no_unique_address]] std::conditional_t<has_contact_law, detail::WallPass<History>, detail::NoContactState> walls_;
  [[no_unique_address]] long_range_state_type lr_;
  RotationReport last_rotation_report_;
  [[no_unique_address]] std::conditional_t<has_rotation_integrator, detail::RotationPass<rotation_type>,
                                           detail::Absent> turning_{};
  std::optional<double> expected_speed_;
  BodyOrder body_order_ = BodyOrder::space_filling;
  int threads_ = parallel::default_threads();
  parallel::Team team_;  ///< the team of the step running now
  bool rebuild_pending_ = false;  ///< the moves of this step found the neighbour list stale
  std::array<parallel::SharePlan, 2> plans_;  ///< [Work] the shares of the bodies (plan_shares)
  bool shares_stale_ = true;  ///< a list changed since the shares were weighed
  std::vector<std::uint32_t> share_touching_;  ///< scratch of plan_shares
  std::size_t steps_since_balance_ = 0;
  std::size_t share_bodies_ = 512;  ///< set_min_bodies_per_thread
  std::vector<std::uint32_t> material_;  ///< [stored body] its material (has_materials only)
  std::vector<std::uint32_t> order_;  ///< add_particle() index of stored body k; empty: the same
  std::vector<std::uint32_t> rank_;   ///< stored place of body i (the inverse of order_)
  std::uint64_t stamp_ = 0;           ///< changes whenever the state does
  mutable std::uint64_t user_view_stamp_ = ~std::uint64_t{0};
  mutable BodyArrays user_bodies_;    ///< bodies() in add_particle() order, when order_ is not empty
  mutable SphereArrays user_spheres_;
  double min_radius_ = std::numeric_limits<double>::infinity();
  double max_radius_ = 0.0;
  double min_mass_ = std::numeric_limits<double>::infinity();
  double max_mass_ = 0.0;
  double min_density_ = std::numeric_limits<double>::infinity();
  double max_reach_ = 0.0;
  double dt_ = 0.0;
  double time_ = 0.0;
  std::size_t step_count_ = 0;
  std::size_t rebuilds_ = 0;
  bool initialized_ = false;
  bool accept_overlaps_ = false;
  std::vector<unsigned char> bad_;  ///< [thread] its range of the last kick or drift saw a non-finite value
};

}  // namespace grains
