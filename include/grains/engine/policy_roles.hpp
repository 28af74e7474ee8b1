#pragma once
// grains::detail::PolicyRoles<Particle, Policies...>: the role each policy of a Simulation's pack
// plays (contact law, long-range potential, rotation integrator, neighbour search, boundary,
// fields), looked up once by the concept it models, and what the scene's passes take from that:
// which exist, which run on each thread's share, how shares align. A role the pack does not name
// is detail::Absent, an empty type that is never called, so leaving it out costs nothing.
#include <cstddef>
#include <grains/concepts/boundary.hpp>
#include <grains/concepts/checkpointable.hpp>
#include <grains/concepts/contact_law.hpp>
#include <grains/concepts/damping_solver.hpp>
#include <grains/concepts/field.hpp>
#include <grains/concepts/long_range_potential.hpp>
#include <grains/concepts/neighbor_search.hpp>
#include <grains/concepts/particle_shape.hpp>
#include <grains/concepts/rotation_integrator.hpp>
#include <grains/core/policy_pack.hpp>
#include <grains/passes/pass_declarations.hpp>
#include <grains/rotation/default_name.hpp>
#include <tuple>
#include <type_traits>

namespace grains::detail {

template <class>
inline constexpr bool always_false = false;

template <class T>
struct is_contact_law : std::bool_constant<ContactLaw<T>> {};
template <class T>
struct is_long_range : std::bool_constant<LongRangePotential<T>> {};
template <class T>
struct is_rotation : std::bool_constant<RotationIntegrator<T>> {};
template <class T>
struct is_neighbor : std::bool_constant<NeighborSearch<T>> {};
template <class T>
struct is_boundary : std::bool_constant<Boundary<T>> {};
template <class T>
struct is_field : std::bool_constant<Field<T>> {};
template <class T>
struct is_damping_solver : std::bool_constant<DampingSolver<T>> {};

template <class T>
inline constexpr int policy_kinds =
    int{ContactLaw<T>} + int{LongRangePotential<T>} + int{RotationIntegrator<T>} +
    int{NeighborSearch<T>} + int{Boundary<T>} + int{Field<T>} + int{DampingSolver<T>};

/// Instantiated once per policy type, so that the compiler's note names the offending type.
template <class T>
struct check_policy_type {
  static_assert(policy_kinds<T> != 0,
                "grains::Simulation: this policy type models no grains policy concept (ContactLaw, "
                "LongRangePotential, RotationIntegrator, NeighborSearch, Boundary, Field, "
                "DampingSolver); check its members against the concept it is meant to model");
  static_assert(policy_kinds<T> <= 1,
                "grains::Simulation: this policy type models more than one policy concept, so its "
                "role is ambiguous; split it into one type per role");
  static constexpr bool ok = true;
};

/// Stand-in for an absent policy kind: an empty type that is never called.
struct Absent {};
inline constexpr Absent absent{};

struct NoContactState {};
struct NoLongRangeState {};

template <class L, bool>
struct history_of {
  using type = char;
};
template <class L>
struct history_of<L, true> {
  using type = typename L::History;
};

template <ParticleShape Particle, class... Policies>
struct PolicyRoles {
  static_assert((check_policy_type<Policies>::ok && ...));
  static_assert(count_v<is_contact_law, Policies...> <= 1,
                "grains::Simulation: at most one ContactLaw may be given; this pack has several");
  static_assert(count_v<is_long_range, Policies...> <= 1,
                "grains::Simulation: at most one LongRangePotential may be given; this pack has "
                "several");
  static_assert(count_v<is_rotation, Policies...> <= 1,
                "grains::Simulation: at most one RotationIntegrator may be given; this pack has "
                "several");
  static_assert(
      count_v<is_neighbor, Policies...> <= 1,
      "grains::Simulation: at most one NeighborSearch may be given; this pack has several");
  static_assert(count_v<is_boundary, Policies...> <= 1,
                "grains::Simulation: at most one Boundary may be given; this pack has several");
  static_assert(count_v<is_damping_solver, Policies...> <= 1,
                "grains::Simulation: at most one DampingSolver (grains::ImplicitDamping) may be "
                "given; this pack has several");

  using Tuple = std::tuple<Policies...>;
  static constexpr std::size_t spheres_per_body = Particle::sphere_count;
  static constexpr bool has_contact_law = count_v<is_contact_law, Policies...> == 1;
  static constexpr bool has_long_range = count_v<is_long_range, Policies...> == 1;
  static constexpr bool names_rotation_integrator = count_v<is_rotation, Policies...> == 1;
  static constexpr bool uses_default_rotation = !Particle::isotropic && !names_rotation_integrator;
  static constexpr bool has_rotation_integrator =
      names_rotation_integrator || uses_default_rotation;
  static constexpr bool has_neighbor_search = count_v<is_neighbor, Policies...> == 1;
  static constexpr bool has_boundary = count_v<is_boundary, Policies...> == 1;
  static constexpr std::size_t field_count = count_v<is_field, Policies...>;

  using contact_law_type = typename find_policy<is_contact_law, Absent, Policies...>::type;
  using long_range_type = typename find_policy<is_long_range, Absent, Policies...>::type;
  using rotation_type =
      typename find_policy<is_rotation,
                           std::conditional_t<uses_default_rotation, DefaultRotation, Absent>,
                           Policies...>::type;
  using neighbor_type = typename find_policy<is_neighbor, Absent, Policies...>::type;
  using boundary_type = typename find_policy<is_boundary, Absent, Policies...>::type;
  using History = typename history_of<contact_law_type, has_contact_law>::type;

  /// The law may leave its damping to an implicit solve (StiffDampingLaw).
  static constexpr bool law_may_be_stiff = StiffDampingLaw<contact_law_type>;
  static constexpr bool has_damping_solver = count_v<is_damping_solver, Policies...> == 1;
  static_assert(!has_damping_solver || law_may_be_stiff,
                "grains::Simulation: grains::ImplicitDamping solves a contact law's stiff damping, "
                "but this scene's law has none (a StiffDampingLaw such as HertzMindlin); drop it");
  /// The scene compiles the implicit solve: its law may ask for it and it names ImplicitDamping.
  static constexpr bool implicit_damping_possible = law_may_be_stiff && has_damping_solver;
  static constexpr bool has_materials = MultiMaterialLaw<contact_law_type>;
  /// The neighbour search also lists body pairs for the long-range potential.
  static constexpr bool has_body_list = has_neighbor_search && BodyNeighborSearch<neighbor_type>;
  static_assert(defined_where_needed<uses_default_rotation, DefaultRotation>(),
                "grains::Simulation: anisotropic particles in a scene that names no rotation "
                "scheme turn with grains::DefaultRotation: #include <grains/rotation/default.hpp> "
                "(particle/clump.hpp includes it), or name a scheme");
  /// Each share turns its own bodies: isotropic bodies, or a rotation scheme that takes slices of
  /// the scene (then the shares start and end on slice boundaries).
  static constexpr bool turns_by_share = !has_rotation_integrator || SlicedRotation<rotation_type>;
  static constexpr std::size_t share_align =
      has_rotation_integrator && turns_by_share ? rotation_slice : 8;
  /// Each share tests its own spheres against the Verlet skin (a neighbour search with a ranged
  /// needs_rebuild); else the whole list is tested in the serial part.
  static constexpr bool shares_test_skin =
      has_contact_law && has_neighbor_search && ShareCheckedNeighborSearch<neighbor_type>;

  /// The policy of type P, or `absent` for a role the pack does not name.
  template <class P>
  static const auto& get(const Tuple& policies) {
    if constexpr (std::is_same_v<P, Absent>)
      return absent;
    else
      return std::get<P>(policies);
  }
  /// f(field) for every Field of the pack, in pack order.
  template <class F>
  static void for_each_field(const Tuple& policies, F&& f) {
    (
        [&]<class P>(const P& p) {
          if constexpr (Field<P>) f(p);
        }(std::get<Policies>(policies)),
        ...);
  }
};

}  // namespace grains::detail
