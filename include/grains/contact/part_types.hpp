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
#include <grains/core/message_number.hpp>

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

/// The mean of a pair's two values (grains::Materials' convention for restitution, damping times
/// and friction where no pair value is given): a itself when they are equal, no overflow.
inline double pair_mean(double a, double b) { return a == b ? a : 0.5 * a + 0.5 * b; }

}  // namespace grains::contact
