#pragma once
// Field: a body force from an external potential (gravity, ...), applied to all bodies at once.
#include <Eigen/Core>
#include <concepts>
#include <cstddef>
#include <grains/core/exact_sum.hpp>
#include <grains/state/body_arrays.hpp>

namespace grains {

/// A field adds its force to every body (a vectorisable loop over the arrays) and reports its
/// potential energy for the energy balance. A field may also offer add_forces(b, first, last),
/// the force on bodies [first, last) alone: then each thread of a step adds it to its own share
/// (otherwise one thread adds it to all bodies, between the moves and the contacts).
template <class F>
concept Field = requires(const F& f, BodyArrays& b, const BodyArrays& cb) {
  { f.add_forces(b) } -> std::same_as<void>;
  { f.potential_energy(cb) } -> std::convertible_to<double>;  // [J]
  { f.validate() } -> std::same_as<void>;
};

/// A field that also adds its force to bodies [first, last) alone: each thread of a step adds it
/// to its own share of the bodies (a plain Field is added by one thread to all of them).
template <class F>
concept RangedField = Field<F> &&
    requires(F& f, BodyArrays& b, std::size_t first, std::size_t last) {
  f.add_forces(b, first, last);
};

/// A field whose potential energy is a sum of one term per body (or several), which it adds to an
/// exact sum for bodies [first, last): the energy then does not depend on the bodies' order or on
/// which rank holds which (the engine sums every field's terms into one ExactSum;
/// grains::mpi::DistributedSimulation needs it of every field). potential_energy(b) is then the
/// exact sum over all bodies, rounded once.
template <class F>
concept ExactFieldEnergy = Field<F> &&
    requires(const F& f, const BodyArrays& b, ExactSum& sum, std::size_t first, std::size_t last) {
  f.add_potential_energy(b, sum, first, last);
};

/// A field of one uniform acceleration g [m/s^2] (gravity): the default expected impact speed
/// counts a fall across the scene along it.
template <class F>
concept UniformField = Field<F> && requires(const F& f) {
  { f.acceleration } -> std::convertible_to<Eigen::Vector3d>;
};

}  // namespace grains
