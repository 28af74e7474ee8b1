#pragma once
// Field: a body force from an external potential (gravity, ...), applied to all bodies at once.
#include <concepts>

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

}  // namespace grains
