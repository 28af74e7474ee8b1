#pragma once
// grains::ImplicitDamping: the policy that solves a contact law's stiff normal damping implicitly,
// one backward-Euler impulse per contact over each step (passes/stiff_damping.hpp;
// docs/contacts.md, "Stiff damping"). Name it among a Simulation's policies where the law may
// integrate its damping implicitly (HertzMindlin::stiff_damping); a scene without it compiles no
// implicit solve, and a law that asks for one there is refused at initialize(). How the impulses
// are solved: Simulation::set_stiff_damping_solver.
#include <grains/concepts/damping_solver.hpp>
#include <grains/passes/stiff_damping.hpp>

namespace grains {

struct ImplicitDamping {
  static constexpr bool solves_stiff_damping = true;
  void validate() const {}
  /// Nothing of its own to save: the solve's settings and state are the Simulation's.
  template <class Archive>
  void checkpoint(Archive&) {}
};

}  // namespace grains
