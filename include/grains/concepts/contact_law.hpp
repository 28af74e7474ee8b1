#pragma once
// ContactLaw: the force between two touching primary spheres of different bodies (or a sphere and a
// plane wall), with a per-contact history slot and the time step the law tolerates.
#include <Eigen/Core>
#include <array>
#include <bit>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <grains/core/time_step_limit.hpp>
#include <type_traits>
#include <utility>

namespace grains {

/// Geometry and kinematics of one contact, as the simulation hands it to the law.
struct ContactPoint {
  Eigen::Vector3d normal;   ///< unit normal, pointing from partner j towards sphere i
  double overlap;           ///< delta = r_i + r_j - |x_i - x_j| [m], > 0
  double effective_radius;  ///< R* = r_i r_j / (r_i + r_j) [m]; r_i for a plane wall
  double effective_mass;    ///< m* = m_I m_J / (m_I + m_J) of the bodies [kg]; m_I for a wall
  Eigen::Vector3d relative_velocity;  ///< v_i - v_j at the contact point [m/s]
  /// The contact's pair of materials, for a law that has several (grains::Materials: its table
  /// index); 0 otherwise.
  std::uint32_t pair = 0;
};

/// The law's answer: force on sphere i (the partner gets its negative) and the energy terms of the
/// step that ends at this evaluation (the simulation sums them for the energy balance).
struct ContactForce {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  ///< [N], world frame, on sphere i
  double elastic_energy = 0.0;                      ///< energy stored in the contact now [J]
  double damping_dissipated =
      0.0;  ///< work of the normal damping force over the last step [J], >= 0
  double friction_dissipated =
      0.0;  ///< tangential (and couple) work over the last step not stored elastically [J]
};

/// Many contacts at once, as structure of arrays (lane k is one contact), for a law's lane-wise
/// kernel: the same quantities as ContactPoint and ContactForce. The simulation fills the inputs
/// for a block of touching contacts, the kernel writes the outputs; no pointer aliases another.
struct ContactLanes {
  std::size_t size = 0;        ///< number of contacts (lanes)
  const double* nx = nullptr;  ///< unit normal, from partner j towards sphere i
  const double* ny = nullptr;
  const double* nz = nullptr;
  const double* overlap = nullptr;           ///< [m], > 0
  const double* effective_radius = nullptr;  ///< R* [m]
  const double* effective_mass = nullptr;    ///< m* [kg]
  const double* vx = nullptr;  ///< relative velocity v_i - v_j at the contact point [m/s]
  const double* vy = nullptr;
  const double* vz = nullptr;
  double* fx = nullptr;  ///< force on sphere i [N]
  double* fy = nullptr;
  double* fz = nullptr;
  double* elastic_energy = nullptr;       ///< [J], as ContactForce
  double* damping_dissipated = nullptr;   ///< [J]
  double* friction_dissipated = nullptr;  ///< [J]
  /// The contacts' histories as columns, read and updated in place: the double at byte offset o
  /// of lane k's History is history[o / sizeof(double) * history_stride + k] (stride 1 and one
  /// lane: the History object itself).
  double* history = nullptr;
  std::size_t history_stride = 0;
  /// Each lane's ContactPoint::pair, for a law that has several materials (grains::Materials);
  /// null otherwise.
  const std::uint32_t* pair = nullptr;
  /// For a kernel that applies couples (CoupleKernel): the angular velocities of body I and of
  /// body J (0 for a wall) [rad/s], world frame, and the couple on body I [N m] the kernel
  /// writes (body J gets its negative); null otherwise.
  const double *wix = nullptr, *wiy = nullptr, *wiz = nullptr;
  const double *wjx = nullptr, *wjy = nullptr, *wjz = nullptr;
  double *mx = nullptr, *my = nullptr, *mz = nullptr;

  /// Lanes first ... first + count - 1 of these, as lanes 0 ... count - 1.
  ContactLanes sub(std::size_t first, std::size_t count) const {
    auto at = [first](auto* p) { return p ? p + first : p; };
    return {count,
            at(nx),
            at(ny),
            at(nz),
            at(overlap),
            at(effective_radius),
            at(effective_mass),
            at(vx),
            at(vy),
            at(vz),
            at(fx),
            at(fy),
            at(fz),
            at(elastic_energy),
            at(damping_dissipated),
            at(friction_dissipated),
            at(history),
            history_stride,
            at(pair),
            at(wix),
            at(wiy),
            at(wiz),
            at(wjx),
            at(wjy),
            at(wjz),
            at(mx),
            at(my),
            at(mz)};
  }
};

/// A History the lane-wise path stores as columns: doubles only (so that std::bit_cast to an
/// array of doubles is its list of fields). Not required standard-layout: a history may extend
/// another by inheritance (contact::CoupleHistory), the base's fields keeping their columns.
template <class History>
concept DoublesOnly = std::is_trivially_copyable_v<History> && sizeof(History) % sizeof(double) ==
                          0 &&
                      alignof(History) == alignof(double);

/// Column index of a History field (its place among the doubles of DoublesOnly<H>).
template <class H>
requires DoublesOnly<H>
constexpr std::size_t history_field_index(double H::*field) {
  constexpr std::size_t n = sizeof(H) / sizeof(double);
  H h{};
  h.*field = 1.0;
  const auto a = std::bit_cast<std::array<double, n>>(h);
  H zero{};
  const auto z = std::bit_cast<std::array<double, n>>(zero);
  for (std::size_t i = 0; i < n; ++i)
    if (a[i] != z[i]) return i;
  return n;
}

/// Lane k's value of History field Field in c.history (Field = &History::member).
template <auto Field>
double* history_column(const ContactLanes& c, std::size_t k) {
  constexpr std::size_t f = history_field_index(Field);
  return c.history + f * c.history_stride + k;
}

/// A prepared kernel may evaluate a block of contacts in one call, written as a kernel the
/// compiler keeps in SIMD registers; the simulation then calls it instead of force(). Its answer
/// for each lane must be the one force() gives for that contact alone. Its History holds doubles
/// only (ContactLanes::history).
template <class K, class History>
concept LaneContactKernel = DoublesOnly<History> &&
    requires(const K& k, const ContactLanes& lanes, double dt) {
  k.force_lanes(lanes, dt);
};

/// The scales that set how fast contacts are: the extreme spheres and bodies, the fastest impact.
struct ContactScale {
  double min_radius;      ///< smallest primary-sphere radius [m]
  double max_radius;      ///< largest primary-sphere radius [m]
  double min_mass;        ///< mass of the lightest body [kg]
  double min_density;     ///< lowest body density [kg/m^3] (Rayleigh time)
  double max_speed;       ///< largest relative impact speed expected [m/s]
  double max_mass = 0.0;  ///< mass of the heaviest body [kg] (the largest overlap)
  // Which limits to state (grains::Materials asks for one kind at a time, each of its own pair of
  // materials); a law that ignores these states more, which is only stricter.
  bool sphere_pairs = true;  ///< contacts between two spheres
  bool walls = true;         ///< sphere-wall contacts
  bool rayleigh = true;      ///< the Rayleigh time of the bodies' material
};

namespace detail {
/// What the contact pass calls: the law's prepared() kernel where it has one, else the law.
template <class C>
auto prepared_kernel(const C& c) {
  if constexpr (requires { c.prepared(); })
    return c.prepared();
  else
    return c;
}
}  // namespace detail

/// A contact law keeps per-contact memory in `History` (trivially copyable, value-initialised
/// to "no history" when a contact starts), computes the force, and states the step it tolerates.
/// It may offer `prepared()`, returning an object with the same `force` and precomputed material
/// constants; the simulation then calls that one in its contact loop.
template <class C>
concept ContactLaw = std::is_trivially_copyable_v<typename C::History> &&
    requires(const C& c, const ContactPoint& p, typename C::History& h, double dt,
             const ContactScale& scale) {
  { c.force(p, h, dt) } -> std::same_as<ContactForce>;
  { c.time_step_limit(scale) } -> std::same_as<TimeStepLimit>;
  { c.validate() } -> std::same_as<void>;
};

/// A law that states its own limits on impacts (e.g. Hertz's small strain): check_impact(scale)
/// throws ImpactBeyondModel for an impact it does not model.
template <class C>
concept ImpactCheckedLaw = ContactLaw<C> && requires(const C& c, const ContactScale& scale) {
  c.check_impact(scale);
};

/// A prepared kernel that applies couples besides its force (ContactModel with a rolling or
/// twisting part): the contact passes then hand it the angular velocities and add its couples to
/// the torques (ContactLanes::wix ... mz). A kernel without applies_couples costs nothing.
template <class K>
concept CoupleKernel = requires {
  requires K::applies_couples;
};

/// A prepared kernel of several materials (grains::Materials): contacts carry a material pair.
template <class K>
concept MaterialPairKernel = requires {
  K::material_pairs;
};

/// A law whose prepared kernel has several materials (MaterialPairKernel).
template <class C>
concept MultiMaterialLaw =
    MaterialPairKernel<decltype(detail::prepared_kernel(std::declval<const C&>()))>;

/// A prepared kernel that may leave its normal damping to the implicit solve
/// (passes/stiff_damping.hpp): implicit_damping() says whether it does, clamps() whether Eq. 5 is
/// clamped at zero force, elastic_and_damping(overlap, R*, m*, pair) gives the elastic normal
/// force [N] and the dashpot [kg/s].
template <class K>
concept StiffDampingKernel = requires(const K& k) {
  { k.implicit_damping() } -> std::convertible_to<bool>;
  { k.clamps() } -> std::convertible_to<bool>;
  k.elastic_and_damping(1.0, 1.0, 1.0, 0u);
};

/// A law whose prepared kernel can integrate its normal damping implicitly (StiffDampingKernel).
template <class C>
concept StiffDampingLaw =
    StiffDampingKernel<decltype(detail::prepared_kernel(std::declval<const C&>()))>;

}  // namespace grains
