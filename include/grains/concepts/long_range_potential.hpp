#pragma once
// LongRangePotential: a pair force between particle centres of mass beyond contact.
#include <concepts>
#include <grains/core/time_step_limit.hpp>

namespace grains {

/// Force and energy of one pair at centre distance r.
struct LongRangePair {
  double force_over_r = 0.0;  ///< -(1/r) dV/dr [N/m]: the force on i is force_over_r * (x_i - x_j)
  double energy = 0.0;        ///< V(r) [J]
};

/// A central pair potential between particle centres of mass with a finite cut-off, which sizes the
/// body neighbour list (BodyNeighborSearch::rebuild_bodies). `spheres_per_particle` is the m of the
/// paper's Eq. 9 (force scaled by m). pair(r, m) for r > 0: zero force and energy from cutoff() on.
/// time_step_limit(min_mass, m): the step the potential tolerates for bodies of at least min_mass
/// [kg] (e.g. from its largest stiffness, see grains::CoarseLennardJones).
template <class L>
concept LongRangePotential = requires(const L& l, double r, double spheres_per_particle,
                                      double min_mass) {
  { l.cutoff() } -> std::convertible_to<double>;  // [m]
  { l.pair(r, spheres_per_particle) } -> std::same_as<LongRangePair>;
  { l.time_step_limit(min_mass, spheres_per_particle) } -> std::same_as<TimeStepLimit>;
  { l.validate() } -> std::same_as<void>;
};

}  // namespace grains
