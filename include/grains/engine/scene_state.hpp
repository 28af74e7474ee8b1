#pragma once
// grains::detail::SceneState<Particle, Policies...>: what a grains::Simulation holds (its
// policies, bodies, spheres, passes, settings, schedule, user order and extent) and what follows
// from that state alone: the lists (sphere pairs, body pairs, material pairs), the set-up of
// initialize(), the checks and stops of a step, and the checkpoint layout (docs/checkpoint.md; its
// I/O is engine/scene_checkpoint.hpp's).
// Simulation (simulation.hpp) derives from it and adds the API and the step; nothing here calls
// into the step.
#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/concepts/field.hpp>
#include <grains/core/exact_sum.hpp>
#include <grains/engine/checkpoint_declarations.hpp>
#include <grains/engine/particle_input.hpp>
#include <grains/engine/policy_roles.hpp>
#include <grains/engine/reports.hpp>
#include <grains/engine/run_settings.hpp>
#include <grains/engine/step_schedule.hpp>
#include <grains/engine/time_step_guard.hpp>
#include <grains/passes/pass_declarations.hpp>
#include <grains/passes/rotation_pass.hpp>
#include <grains/passes/translation.hpp>
#include <grains/state/user_order.hpp>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

namespace grains::detail {

/// G is named once among Types.
template <class G, class... Types>
concept given_once = ((std::is_same_v<G, Types> ? 1 : 0) + ... + 0) == 1;
/// Given is a selection of the pack Policies: each given type one of them, none given twice.
template <class... Given>
struct PolicySelection {
  template <class... Policies>
  static constexpr bool of = (given_once<Given, Policies...> && ...) &&
                             (given_once<Given, Given...> && ...);
};

template <class P, class First, class... Rest>
const P& find_given(const First& first, const Rest&... rest) {
  if constexpr (std::is_same_v<P, First>)
    return first;
  else
    return find_given<P>(rest...);
}
/// Policy P: the one given, else P's default.
template <class P, class... Given>
P pick_policy(const Given&... given) {
  if constexpr ((std::is_same_v<P, Given> || ...)) {
    return find_given<P>(given...);
  } else {
    static_assert(std::is_default_constructible_v<P>,
                  "grains::Simulation: a policy left out of the constructor is default-"
                  "constructed, and this one has no default; give it");
    return P{};
  }
}

template <ParticleShape Particle, class... Policies>
class SceneState {
 protected:
  using roles = PolicyRoles<Particle, Policies...>;
  using rotation_type = typename roles::rotation_type;
  using neighbor_type = typename roles::neighbor_type;
  using History = typename roles::History;
  using Schedule = StepSchedule<roles::share_align>;
  static constexpr std::size_t spheres_per_body = Particle::sphere_count;
  static constexpr bool has_contact_law = roles::has_contact_law;
  static constexpr bool has_long_range = roles::has_long_range;
  static constexpr bool uses_default_rotation = roles::uses_default_rotation;
  static constexpr bool has_rotation_integrator = roles::has_rotation_integrator;
  static constexpr bool has_neighbor_search = roles::has_neighbor_search;
  static constexpr bool has_boundary = roles::has_boundary;
  static constexpr bool implicit_damping_possible = roles::implicit_damping_possible;
  static constexpr bool has_materials = roles::has_materials;
  static_assert(
      defined_where_needed<has_contact_law, ContactPass<typename roles::contact_law_type>>(),
      "grains::Simulation: a scene with a contact law needs the contact passes: "
      "#include <grains/passes/contact_passes.hpp> (grains' own laws include it; a law "
      "of your own includes it beside <grains/concepts/contact_law.hpp>)");
  static_assert(
      defined_where_needed<has_long_range, LongRangePass<typename roles::long_range_type>>(),
      "grains::Simulation: a scene with a long-range potential needs its pass: "
      "#include <grains/passes/long_range_pass.hpp> (grains' own potentials include it; "
      "a potential of your own includes it beside "
      "<grains/concepts/long_range_potential.hpp>)");

  SceneState() requires(std::is_default_constructible_v<Policies>&&...) = default;
  explicit SceneState(Policies... policies) : policies_(std::move(policies)...) {}
  /// Some of the policies, each type once, in any order; the others default-constructed.
  template <class... Given>
  requires(sizeof...(Given) < sizeof...(Policies) &&
           PolicySelection<Given...>::template of<Policies...>) explicit SceneState(Given... given)
      : policies_(pick_policy<Policies>(given...)...) {}

  /// Rebuilds the sphere list and carries the history of every live contact over: both lists are
  /// sorted by (i, j), so one merge pass pairs old and new entries (no hashing).
  void rebuild_neighbors() {
    if constexpr (has_contact_law && has_neighbor_search) {
      contact_.save_live();
      if constexpr (ThreadedNeighborSearch<neighbor_type>)
        neighbors().set_threads(schedule_.threads());
      neighbors().rebuild(spheres_, 0.0);
      ++rebuilds_;
      schedule_.lists_changed();
      if constexpr (has_boundary && SkinnedNeighborSearch<neighbor_type>)
        walls_.rebuild(spheres_, bodies_.size(), neighbors().skin());
      contact_.relist(neighbors().pairs(), spheres_, bodies_, pair_of_bodies());
    }
  }

  /// The fields' forces on bodies [b, e): with by_share, only the fields that offer a ranged
  /// add_forces (each thread its own share, in the moves); else only the others (on one thread,
  /// for every body).
  void add_fields(bool by_share, std::size_t b, std::size_t e) {
    std::apply(
        [&](auto&... p) {
          (
              [&]<class P>(P& policy) {
                if constexpr (RangedField<P>) {
                  if (by_share) policy.add_forces(this->bodies_, b, e);
                } else if constexpr (Field<P>) {
                  if (!by_share) policy.add_forces(this->bodies_);
                }
              }(p),
              ...);
        },
        policies_);
  }
  /// The fields' potential energies into `sum` [J]: an ExactFieldEnergy field's terms of bodies
  /// [first, last); a plain Field's potential_energy of all the bodies, as one term (with first
  /// = 0 and last = the body count only: its sum is its own).
  void add_field_energies(ExactSum& sum, std::size_t first, std::size_t last) const {
    roles::for_each_field(policies_, [&]<class F>(const F& f) {
      if constexpr (ExactFieldEnergy<F>)
        f.add_potential_energy(bodies_, sum, first, last);
      else
        sum.add(f.potential_energy(bodies_));
    });
  }
  // ---- lists ---------------------------------------------------------------------------------

  std::span<const SpherePair> pair_list() const {
    if constexpr (has_neighbor_search)
      return neighbors().pairs();
    else
      return contact_.own_pairs;
  }
  /// The body-pair list, rebuilt first when needed.
  auto body_pair_list() {
    if constexpr (roles::has_body_list) {
      auto& nb = neighbors();
      if (nb.bodies_need_rebuild(bodies_)) {
        nb.rebuild_bodies(bodies_,
                          roles::template get<typename roles::long_range_type>(policies_).cutoff());
        lr_.list_changed();
        schedule_.lists_changed();
      }
      return std::span(nb.body_pairs());
    } else {
      return lr_.own_pairs();
    }
  }
  /// The body-pair list as it is.
  auto current_body_pairs() const {
    if constexpr (roles::has_body_list)
      return std::span(neighbors().body_pairs());
    else
      return lr_.own_pairs();
  }
  /// The material pair of bodies I and J, and of body I with the walls (0 for one material).
  auto pair_of_bodies() const {
    if constexpr (has_materials)
      return [this](std::uint32_t I, std::uint32_t J) -> std::uint32_t {
        return contact_.kernel.pair(material_[I], material_[J]);
      };
    else
      return [](std::uint32_t, std::uint32_t) -> std::uint32_t { return 0u; };
  }
  auto wall_pair() const {
    if constexpr (has_materials)
      return [this](std::uint32_t I) -> std::uint32_t {
        return contact_.kernel.wall_pair(material_[I]);
      };
    else
      return [](std::uint32_t) -> std::uint32_t { return 0u; };
  }

  // ---- set-up --------------------------------------------------------------------------------

  void validate_policies() const {
    (
        [&]<class P>(const P& p) {
          if constexpr (Validated<P>) p.validate();
        }(std::get<Policies>(policies_)),
        ...);
  }
  /// What initialize() refuses before it changes anything.
  void check_setup() {
    if (!(dt() > 0.0))
      throw std::logic_error("grains::Simulation::initialize: call set_time_step(dt) first");
    validate_policies();  // again: policy<P>() may have changed a parameter since the constructor
    if constexpr (has_materials)
      check_materials(material_, law().size(), [&](std::uint32_t b) { return user_body(b); });
    if constexpr (implicit_damping_possible)
      stiff_.template check_scene<std::remove_cvref_t<decltype(rotation())>>(
          prepared_kernel(law()));
    else if constexpr (roles::law_may_be_stiff)
      if (prepared_kernel(law()).implicit_damping())
        throw std::logic_error(
            "grains::Simulation::initialize: the contact law integrates its damping implicitly "
            "(HertzMindlin::stiff_damping, contact::Viscous::implicit) but the scene has no "
            "implicit solve; add grains::ImplicitDamping to the Simulation's policies "
            "(#include <grains/contact/implicit_damping.hpp>)");
  }
  /// The walls' start: their planes, and the initial overlaps with them checked, each named by
  /// the user's particle and primary sphere.
  void start_walls() {
    if constexpr (has_boundary)
      walls_.start(boundary().planes(), spheres_, settings_.accept_initial_overlaps,
                   [this](std::size_t s) {
                     return "particle " + std::to_string(user_body(spheres_.owner[s])) +
                            " (primary sphere " +
                            std::to_string(order_.user_sphere(static_cast<std::uint32_t>(s))) + ")";
                   });
  }
  /// The walls' start, the kernel, the first lists and the overlap check (initialize()).
  /// The law's kernel, and whether the contacts keep their energy terms (the run's setting).
  void prepare_contact_kernel() {
    contact_.prepare_kernel(law());
    contact_.out.energies = settings_.energy_tracking;
    if constexpr (has_boundary) walls_.keep_energies(settings_.energy_tracking);
  }
  void start_contacts() {
    start_walls();
    prepare_contact_kernel();
    if constexpr (has_neighbor_search)
      rebuild_neighbors();
    else
      contact_.list_all_pairs(spheres_, bodies_, pair_of_bodies());
    // Without a neighbour list's skin, every sphere is a candidate of every plane.
    if constexpr (has_boundary)
      if (!walls_.listed())
        walls_.rebuild(spheres_, bodies_.size(), std::numeric_limits<double>::infinity());
    check_initial_overlaps(
        pair_list(), spheres_, settings_.accept_initial_overlaps,
        [this](std::uint32_t s) { return user_body(spheres_.owner[s]); },
        [this](std::uint32_t s) { return order_.user_sphere(s); });
  }
  // ---- checks and stops ----------------------------------------------------------------------

  auto guard() const {
    return TimeStepGuard<roles, std::remove_cvref_t<decltype(rotation())>>{
        policies_, rotation(), extent_, bodies_, spheres_, material_};
  }
  double checked_speed_or_estimate() const {
    if constexpr (has_contact_law)
      if (initialized_) return contact_.checked_speed;
    return expected_speed();
  }
  /// The impact speed the time step is (or will be) checked for [m/s].
  double expected_speed() const {
    if (settings_.expected_impact_speed) return *settings_.expected_impact_speed;
    return guard().estimated_impact_speed();
  }
  /// A first impact faster than the step was checked for (by more than speed_tolerance): the
  /// step checked again at that speed.
  void check_first_impacts(double fastest) {
    if (fastest > speed_tolerance * contact_.checked_speed) {
      guard().refuse_unsafe(dt(), fastest);
      contact_.set_checked_speed(fastest);
    }
  }
  // Impact speeds are checked exactly where they happen (at each contact's first step), finite
  // values in every kick and drift; here only the rotation limit, and the angular velocities.
  void run_checks() {
    std::uint64_t any = 0;
    for (std::size_t i = 0; i < bodies_.size(); ++i)
      any |= non_finite(bodies_.wx[i] + bodies_.wy[i] + bodies_.wz[i]);
    if (any) stop_non_finite();
    if constexpr (has_rotation_integrator) {
      const TimeStepLimit limit = guard().rotation_limit();
      if (dt() > limit.max_dt) throw UnsafeTimeStep(dt(), limit);
    }
  }
  /// The fastest body, when one moves more than tunnelling_fraction x the smallest radius in a
  /// step (a field's kick, a collision cascade): stopped with its speed and the safe step.
  [[noreturn]] void stop_too_fast() {
    ++stamp_;
    throw UnsafeTimeStep(
        dt(), guard().too_fast(step_count_ + 1, [&](std::uint32_t b) { return user_body(b); }));
  }
  /// The first body whose force, torque, velocity, position or angular velocity is not finite,
  /// named with the quantity, the step and the time (non_finite_message).
  [[noreturn]] void stop_non_finite() {
    ++stamp_;  // bodies() shows the state as it is now
    throw_non_finite(
        bodies_, [&](std::size_t i) { return user_body(static_cast<std::uint32_t>(i)); },
        step_count_ + 1, time_, dt());
  }
  /// What reads the last force evaluation needs one.
  void require_initialized(const char* where) const {
    if (!initialized_)
      throw std::logic_error(std::string("grains::Simulation::") + where +
                             ": call initialize() "
                             "(or step()) first; it reads the last force evaluation (contact and "
                             "long-range forces and energies)");
  }
  /// A run's choice made at initialize(): `setter` refused after it, saying why.
  void require_not_initialized(const char* setter, const char* why) const {
    if (initialized_)
      throw std::logic_error(std::string("grains::Simulation::") + setter + ": " + why + "; call " +
                             setter + " before initialize()");
  }
  void require_body(std::size_t i, const char* where) const {
    if (i >= bodies_.size())
      throw std::out_of_range(std::string("grains::Simulation::") + where + ": body " +
                              std::to_string(i) + " does not exist (" +
                              std::to_string(bodies_.size()) + " bodies)");
  }

  // ---- checkpoint ----------------------------------------------------------------------------

  /// Every field of the state, named once for saving and loading (engine/scene_checkpoint.hpp;
  /// the layout of docs/checkpoint.md).
  template <class Scene, class Archive>
  void checkpoint_fields(Archive& a) {
    a.section("grains::Simulation");
    checkpoint_scene_type<Scene>(a);
    a.state("time_step", settings_.time_step);
    a.state("time", time_);
    a.state("step_count", step_count_);
    a.state("rebuilds", rebuilds_);
    a.state("expected_speed", settings_.expected_impact_speed);
    a.state("body_order", settings_.body_order);
    a.state("accept_overlaps", settings_.accept_initial_overlaps);
    a.state("energy_tracking", settings_.energy_tracking);
    extent_.checkpoint(a);
    checkpoint_arrays(a, bodies_, spheres_);
    if constexpr (has_materials) a.state("material", material_);
    order_.checkpoint(a);
    a.state("rotation_report", last_rotation_report_);
    if constexpr (has_contact_law) checkpoint_contacts(a);
    if constexpr (has_long_range) {
      a.section("long range");
      lr_.checkpoint(a);
    }
    std::apply([&](auto&... p) { (checkpoint_policy(a, p), ...); }, policies_);
    if constexpr (uses_default_rotation) checkpoint_policy(a, default_rotation_);
  }

  /// The contact passes' fields, each pass naming its own, in the layout of docs/checkpoint.md.
  template <class Archive>
  void checkpoint_contacts(Archive& a) {
    a.section("contacts");
    contact_.checkpoint_lists(a);
    walls_.checkpoint(a);
    contact_.checkpoint_tally(a);
    walls_.checkpoint_count(a);
    if constexpr (implicit_damping_possible) stiff_.checkpoint(a);
  }
  /// What load_checkpoint does not read because it follows from what it read.
  void derive_after_load() {
    order_.loaded();
    if constexpr (has_contact_law) {
      if constexpr (has_boundary) {
        walls_.set_planes(boundary().planes());  // its parameters were compared on load
        walls_.regroup(spheres_, bodies_.size());
      }
      prepare_contact_kernel();
      contact_.pair_constants(spheres_, bodies_, pair_of_bodies());
      contact_.loaded();
    }
    if constexpr (has_long_range) lr_.list_changed();
    initialized_ = true;
    ++stamp_;
  }

  // ---- the policies by role ------------------------------------------------------------------

  const auto& rotation() const {
    if constexpr (uses_default_rotation || !has_rotation_integrator)
      return default_rotation_;
    else
      return std::get<rotation_type>(policies_);
  }
  auto& rotation() {
    if constexpr (uses_default_rotation || !has_rotation_integrator)
      return default_rotation_;
    else
      return std::get<rotation_type>(policies_);
  }
  const auto& law() const {
    return roles::template get<typename roles::contact_law_type>(policies_);
  }
  auto& neighbors() { return std::get<neighbor_type>(policies_); }
  const auto& neighbors() const { return std::get<neighbor_type>(policies_); }
  const auto& boundary() const { return std::get<typename roles::boundary_type>(policies_); }
  double dt() const noexcept { return settings_.time_step; }
  std::uint32_t user_body(std::uint32_t b) const { return order_.user_body(b); }

  std::tuple<Policies...> policies_;
  [[no_unique_address]] std::conditional_t<uses_default_rotation, DefaultRotation, Absent>
      default_rotation_{};
  BodyArrays bodies_;
  SphereArrays spheres_;
  [[no_unique_address]] std::conditional_t<
      has_contact_law, ContactPass<typename roles::contact_law_type>, NoContactState>
      contact_;
  /// The sphere-wall contacts (empty without walls; passes/wall_pass.hpp).
  [[no_unique_address]] std::conditional_t<has_contact_law, WallPass<History>, NoContactState>
      walls_;
  /// The implicit damping's solve and its scratch (passes/stiff_damping.hpp).
  [[no_unique_address]] std::conditional_t<implicit_damping_possible, StiffDamping, NoContactState>
      stiff_;
  [[no_unique_address]] std::conditional_t<
      has_long_range, LongRangePass<typename roles::long_range_type>, NoLongRangeState>
      lr_;
  [[no_unique_address]] std::conditional_t<has_rotation_integrator, RotationPass<rotation_type>,
                                           Absent>
      turning_{};
  RotationReport last_rotation_report_;
  RunSettings settings_;
  Schedule schedule_;
  UserOrder<spheres_per_body> order_;
  SceneExtent extent_;
  std::vector<std::uint32_t> material_;  ///< [stored body] its material (has_materials only)
  double time_ = 0.0;                    ///< [s]
  std::size_t step_count_ = 0;
  std::size_t rebuilds_ = 0;
  std::uint64_t stamp_ = 0;  ///< changes whenever the state does
  bool initialized_ = false;
};

}  // namespace grains::detail
