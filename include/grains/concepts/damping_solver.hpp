#pragma once
// DampingSolver: the policy that integrates a contact law's stiff normal damping implicitly
// (grains::ImplicitDamping, contact/implicit_damping.hpp). A scene names it only where its law
// may set its damping stiff; without it the scene compiles no implicit solve.

namespace grains {

/// A policy whose `solves_stiff_damping` is true: the scene solves the damping of a law whose
/// prepared kernel says implicit_damping() (StiffDampingLaw) by backward-Euler impulses.
template <class T>
concept DampingSolver = requires {
  requires T::solves_stiff_damping;
};

}  // namespace grains
