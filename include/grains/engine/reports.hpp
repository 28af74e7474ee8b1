#pragma once
// What a Simulation reports besides its arrays: the error a non-finite state raises, one contact
// as the last force evaluation saw it (Simulation::for_each_contact), and the energies of the
// scene (Simulation::energy).
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <grains/core/exact_sum.hpp>
#include <grains/passes/translation.hpp>
#include <grains/state/body_arrays.hpp>
#include <stdexcept>
#include <string>

namespace grains {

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
  double dissipated_friction = 0.0;  ///< tangential and couple work not stored since t0 [J]
  double long_range_jumps = 0.0;     ///< change of V since t0 not done as work (cut-off jumps) [J]
  double kinetic() const { return kinetic_translation + kinetic_rotation; }
  double potential() const { return field_potential + elastic + long_range; }
  double dissipated() const { return dissipated_damping + dissipated_friction; }
  /// Mechanical energy plus what was dissipated, minus what the cut-off jumps injected.
  double total() const { return kinetic() + potential() + dissipated() - long_range_jumps; }
};

namespace detail {
/// Stops a step: the first body whose force, torque, velocity, position or angular velocity is
/// not finite, named (user_body) with the quantity, the step and the time.
template <class UserBody>
[[noreturn]] void throw_non_finite(const BodyArrays& B, UserBody&& user_body, std::size_t step,
                                   double t, double dt) {
  const std::string m = non_finite_message(B, user_body, step, t, dt);
  if (!m.empty()) throw NonFiniteState(m);
  throw NonFiniteState("grains::Simulation: a non-finite value appeared at step " +
                       std::to_string(step) + " but was gone when looked for");
}
/// The kinetic energies of bodies [first, last) added to the exact sums of translation, 1/2 m v^2,
/// and rotation, 1/2 omega . I omega [J]: one term per body, so that the value depends on the
/// set of bodies alone (not on their order, nor on which rank holds which).
inline void add_kinetic(ExactSum& translation, ExactSum& rotation, const BodyArrays& B,
                        std::size_t first, std::size_t last) {
  for (std::size_t i = first; i < last; ++i) {
    translation.add(0.5 * B.mass[i] * (B.vx[i] * B.vx[i] + B.vy[i] * B.vy[i] + B.vz[i] * B.vz[i]));
    rotation.add(0.5 * (B.ix[i] * B.wx[i] * B.wx[i] + B.iy[i] * B.wy[i] * B.wy[i] +
                        B.iz[i] * B.wz[i] * B.wz[i]));
  }
}
/// The contact energy ledgers of bodies [first, last) (BodyArrays::contact_elastic and the rest)
/// added to the exact sums of the elastic energy stored now and of the damping and friction
/// dissipation so far [J]: one term per body.
inline void add_contact_energies(ExactSum& elastic, ExactSum& damping, ExactSum& friction,
                                 const BodyArrays& B, std::size_t first, std::size_t last) {
  for (std::size_t i = first; i < last; ++i) {
    elastic.add(B.contact_elastic[i]);
    damping.add(B.contact_damping[i]);
    friction.add(B.contact_friction[i]);
  }
}
}  // namespace detail

}  // namespace grains
