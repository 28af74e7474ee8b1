#pragma once
// grains::contact::Viscous: normal damping proportional to the normal stiffness, c = gamma_n k_n
// (Ferraz, Eq. 5 with the Hertz part: c = gamma_n E sqrt(R* d) = 2 gamma_n E* sqrt(R* d);
// Brilliantov et al., Phys. Rev. E 53, 5382 (1996), doi:10.1103/PhysRevE.53.5382: the
// viscoelastic sphere, restitution falling with impact speed). A part of grains::ContactModel.
// Validity: explicit steps need c dt / m* < 2 (the model's damping limit); the paper's
// gamma_n = 5e-4 s is far beyond any practical step (docs/contacts.md).
#include <cmath>
#include <grains/contact/part_types.hpp>
#include <stdexcept>
#include <string>

namespace grains::contact {

struct Viscous {
  double gamma_n = 0.0;  ///< damping time [s], >= 0
  /// Integrated implicitly by the Simulation (a backward-Euler impulse per step over the contact
  /// network; docs/contacts.md "Stiff damping"): stable for any gamma_n. Otherwise explicit.
  bool implicit = false;
  /// With implicit and the clamped reading: Eq. 7's Coulomb limit from the elastic normal force
  /// alone instead of the paper's F_el + F_d with the last step's damping force (the default).
  /// Unclamped, the limit is always F_el alone: there the lagged total closed a friction loop of
  /// gain > 1 (docs/contacts.md "Stiff damping").
  bool elastic_friction_limit = false;

  void validate() const {
    if (!(gamma_n >= 0.0) || !std::isfinite(gamma_n))
      throw std::invalid_argument(
          "grains::contact::Viscous: gamma_n must be finite and >= 0 [s], got " +
          message_number(gamma_n));
    if (elastic_friction_limit && !implicit)
      throw std::invalid_argument(
          "grains::contact::Viscous: elastic_friction_limit chooses the Coulomb limit of the "
          "implicit damping; set implicit too");
  }
  template <class A>
  void checkpoint(A& a) const {
    a.param("gamma_n", gamma_n);
    a.param("implicit", implicit);
    a.param("elastic_friction_limit", elastic_friction_limit);
  }
  std::string detail() const { return ", gamma_n = " + message_number(gamma_n) + " s"; }
  /// Two materials (grains::Materials): the mean damping time (a convention; docs/contacts.md).
  static Viscous mix(const Viscous& a, const Viscous& b) {
    if (a.implicit != b.implicit || a.elastic_friction_limit != b.elastic_friction_limit)
      throw std::invalid_argument(
          "grains::Materials: the materials' dampings differ in implicit or "
          "elastic_friction_limit; give every material the same");
    return {pair_mean(a.gamma_n, b.gamma_n), a.implicit, a.elastic_friction_limit};
  }

  struct Prepared {
    double gamma = 0.0;
    bool implicit = false;
    bool elastic_friction_limit = false;
    template <class V, class Mass>
    [[gnu::always_inline]] V coefficient(V stiffness, const Mass&) const {
      return gamma * stiffness;
    }
    double ratio_factor(double r) const { return r; }
  };
  template <class Normal>
  Prepared prepared(const Normal&) const {
    return {gamma_n, implicit, elastic_friction_limit};
  }
};

}  // namespace grains::contact
