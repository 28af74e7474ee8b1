#pragma once
// The vocabulary of grains::ContactModel's parts (contact/contact_model.hpp): what a part is
// given and what it answers in. A part includes this header, not the whole model; the model
// includes it too, so every name is reachable through contact_model.hpp as before. It brings
// grains::message_number (core/message_number.hpp), in which the parts' messages print values.
//
// What a part provides (the parts' headers in contact/parts/ are the examples; docs/extending.md;
// the concepts NormalPart, DampingPart and TangentialPart of concepts/contact_part.hpp check it):
//   Normal:  name; validate(); checkpoint(a); Prepared prepared() with
//              template <class V> Elastic<V> elastic(V overlap, V effective_radius) const;
//            and, for the limits, contact_duration(m, r, v), max_overlap(m, r, v),
//            stiffness_at(overlap, r), restitution_factor(e) (the alpha of c = alpha sqrt(m k)
//            that gives restitution e), optionally rayleigh_time(r, rho).
//   Damping: validate(); checkpoint(a); template <class N> Prepared prepared(const N&) with
//              template <class V, class Mass> V coefficient(V stiffness, const Mass& m) const
//              (m() loads m*, called only by a law that needs it) and double ratio_factor(double r)
//              (the coefficient at stiffness r k over the one at k); detail() for messages.
//   Tangential: validate(); checkpoint(a); template <class N, class D> Prepared prepared(const
//              N&, const D::Prepared&) with bool active() (false: the frictionless kernel runs) and
//              template <class V> Tangential<V> force(const TangentialInput<V>&) const.
//   Rolling: validate(); checkpoint(a); template <class N, class D, class T> Prepared prepared(
//              const N&, const D::Prepared&, const T&) (T: the tangential part, whose friction a
//              couple may take) with template <class V> Rolling<V> couple(const RollingInput<V>&)
//              const; TimeStepLimit time_step_limit(const CoupleScale&) const.
//   Twisting: likewise, with template <class V> Twisting<V> couple(const TwistingInput<V>&) const.
//   (contact::NoRolling and NoTwisting, parts/none.hpp, are the empty slots: no code runs.)
#include <grains/core/message_number.hpp>
#include <grains/core/time_step_limit.hpp>
#include <string>

namespace grains::contact {

/// A normal elastic part's answer at one overlap, lane by lane.
template <class V>
struct Elastic {
  V force;      ///< elastic normal force F_el [N], >= 0 unless the part may pull (may_pull)
  V stiffness;  ///< dF_el / d(overlap) [N/m]
  V energy;     ///< stored elastic energy [J]
};

/// What a tangential part is given: the tangential displacement after this step's rotation and
/// integration, the tangential relative velocity, and the normal state.
template <class V>
struct TangentialInput {
  V sx, sy, sz;    ///< tangential displacement [m]
  V vx, vy, vz;    ///< tangential relative velocity v_t [m/s]
  V normal_force;  ///< |F_n| after the clamp [N] (>= 0)
  V overlap;       ///< [m]
  V stiffness;     ///< normal stiffness [N/m]
  V damping;       ///< normal damping coefficient c [kg/s]
};

/// A tangential part's answer: the force, the displacement to keep (held when sliding), the
/// energy stored in the tangential spring.
template <class V>
struct Tangential {
  V fx, fy, fz;  ///< tangential force on sphere i [N]
  V sx, sy, sz;  ///< displacement kept for the next step [m]
  V energy;      ///< [J]
};

/// What a rolling part is given (all world frame; w = omega_i - omega_j, n the contact normal from
/// j towards i): the rolling angle after this step's rotation into the tangent plane and
/// integration, the rolling angular velocity, the rolling velocity and the normal state.
template <class V>
struct RollingInput {
  V sx, sy, sz;        ///< rolling angle theta_r = int w_r dt [rad], in the tangent plane
  V wx, wy, wz;        ///< rolling angular velocity w_r = w - (w . n) n [rad/s]
  V vx, vy, vz;        ///< rolling velocity v_r = -R* w x n [m/s]
  V effective_radius;  ///< R* [m] (r_i for a wall)
  V effective_mass;    ///< m* [kg] (m_I for a wall)
  V normal_force;      ///< |F_n| after the clamp [N]
  V overlap;           ///< [m]
  V stiffness;         ///< normal stiffness k_n [N/m]
  V damping;           ///< normal damping coefficient c [kg/s]
  double dt;           ///< the step [s]
};

/// A rolling part's answer: the couple on body i (body j gets its negative), the rolling angle
/// to keep (held when the couple is at its limit), the energy stored in the rolling spring.
template <class V>
struct Rolling {
  V mx, my, mz;  ///< couple on body i [N m]
  V sx, sy, sz;  ///< rolling angle kept for the next step [rad]
  V energy;      ///< [J]
};

/// What a twisting part is given: the twist angle after this step's integration and the
/// twisting rate about the normal n (from j towards i), and the normal state.
template <class V>
struct TwistingInput {
  V angle;             ///< twist angle theta_t = int (w . n) dt [rad]
  V rate;              ///< twisting rate (omega_i - omega_j) . n [rad/s]
  V effective_radius;  ///< R* [m]
  V effective_mass;    ///< m* [kg]
  V normal_force;      ///< |F_n| after the clamp [N]
  V overlap;           ///< [m]
  V stiffness;         ///< normal stiffness k_n [N/m]
  V damping;           ///< normal damping coefficient c [kg/s]
  double dt;           ///< the step [s]
};

/// A twisting part's answer: the couple on body i about n (body j gets its negative), the angle
/// to keep, the energy stored in the twisting spring.
template <class V>
struct Twisting {
  V couple;  ///< [N m], along n
  V angle;   ///< [rad]
  V energy;  ///< [J]
};

/// The contact a couple part's time-step limit is asked about (ContactModel::time_step_limit):
/// the lightest pair (or wall contact) at the elastic maximum overlap of the fastest impact.
struct CoupleScale {
  double effective_mass;      ///< m* [kg]
  double effective_radius;    ///< R* [m]
  double overlap;             ///< [m]
  double stiffness;           ///< normal stiffness k_n there [N/m]
  double damping;             ///< normal damping coefficient c there [kg/s]
  double steps_per_contact;   ///< ContactModel's: steps per period of an oscillation
  double damping_resolution;  ///< ContactModel's: largest c dt / inertia
  std::string what;           ///< "sphere-sphere" or "sphere-wall", for the message
};

/// The mean of a pair's two values (grains::Materials' convention for restitution, damping times
/// and friction where no pair value is given): a itself when they are equal, no overflow.
inline double pair_mean(double a, double b) { return a == b ? a : 0.5 * a + 0.5 * b; }

}  // namespace grains::contact
