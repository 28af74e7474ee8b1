#pragma once
// grains::contact::DmtAdhesion: the normal elastic force of two adhesive elastic spheres in the
// Derjaguin-Muller-Toporov model (B. V. Derjaguin, V. M. Muller, Yu. P. Toporov, "Effect of
// contact deformations on the adhesion of particles", J. Colloid Interface Sci. 53, 314 (1975),
// doi:10.1016/0021-9797(75)90018-1): the Hertz force plus a constant pull, the attraction of the
// surfaces around the contact, F = 4/3 E* sqrt(R*) d^{3/2} - 2 pi w R* (w the work of adhesion,
// the energy per area it takes to part the surfaces), so the pull-off force is 2 pi w R*, reached
// at d = 0. Stiffness dF/dd = 2 E* sqrt(R* d) (the pull is constant); stored energy, the work of
// the force from d = 0, 2/5 F_Hertz d - 2 pi w R* d (negative where the pull dominates). A part
// of grains::ContactModel; it declares may_pull, so the model's clamp cuts only the damping's pull.
// Validity: Hertz's (elastic spheres, d << R*), and DMT's: small, stiff spheres of weak adhesion,
// Tabor's parameter (R* w^2 / (E*^2 z0^3))^{1/3} below about 0.1 (z0 the equilibrium separation
// of the surfaces; Tabor, J. Colloid Interface Sci. 58, 2 (1977); Johnson & Greenwood, J.
// Colloid Interface Sci. 192, 326 (1997): above it JKR's neck forms). The pull acts while the
// spheres overlap (d > 0) and vanishes at separation: no neck and no attraction across a gap, so
// the force jumps from 0 to -2 pi w R* at first touch (an energy error of order the pull times
// the step's normal displacement at each touch).
#include <cmath>
#include <grains/contact/part_types.hpp>
#include <grains/contact/parts/hertz.hpp>
#include <stdexcept>
#include <string>

namespace grains::contact {

struct DmtAdhesion {
  static constexpr const char* name = "DMT";
  /// The elastic force may be tensile (grains::may_pull): the clamp keeps the pull.
  static constexpr bool may_pull = true;
  double young_modulus = 0.0;     ///< Y [Pa], > 0 (as Hertz)
  double poisson_ratio = 0.0;     ///< nu, in (-1, 0.5) (as Hertz; MindlinDeresiewicz reads it)
  double work_of_adhesion = 0.0;  ///< w [J/m^2], >= 0 (0: Hertz)

  /// The elastic part without the pull.
  Hertz hertz() const { return {young_modulus, poisson_ratio}; }

  void validate() const {
    hertz().validate();
    if (!(work_of_adhesion >= 0.0) || !std::isfinite(work_of_adhesion))
      throw std::invalid_argument(
          "grains::contact::DmtAdhesion: work_of_adhesion must be finite and >= 0 [J/m^2], got " +
          message_number(work_of_adhesion));
  }
  template <class A>
  void checkpoint(A& a) const {
    hertz().checkpoint(a);
    a.param("work_of_adhesion", work_of_adhesion);
  }
  /// Two materials (grains::Materials): Hertz's equivalent material and the geometric mean of
  /// the works of adhesion (the combining relation w_ab = sqrt(w_a w_b) of surfaces that attract
  /// by dispersion forces; Israelachvili, Intermolecular and Surface Forces, 3rd ed. 2011, ch. 17;
  /// a convention elsewhere). One material gives itself.
  static DmtAdhesion mix(const DmtAdhesion& a, const DmtAdhesion& b) {
    const double w = a.work_of_adhesion == b.work_of_adhesion
                         ? a.work_of_adhesion
                         : std::sqrt(a.work_of_adhesion) * std::sqrt(b.work_of_adhesion);
    const Hertz h = Hertz::mix(a.hertz(), b.hertz());
    return {h.young_modulus, h.poisson_ratio, w};
  }

  /// The pull-off force 2 pi w R* [N] at R* [m].
  double pull_off_force(double r) const { return 2.0 * M_PI * work_of_adhesion * r; }

  struct Prepared {
    Hertz::Prepared hertz{};
    double pull = 0.0;  ///< 2 pi w [N/m]: the pull per unit R*
    template <class V>
    [[gnu::always_inline]] Elastic<V> elastic(V d, V r) const {
      const Elastic<V> h = hertz.template elastic<V>(d, r);
      const V f_c = pull * r;
      return {h.force - f_c, h.stiffness, h.energy - f_c * d};
    }
  };
  Prepared prepared() const { return {hertz().prepared(), 2.0 * M_PI * work_of_adhesion}; }

  double stiffness_at(double d, double r) const { return hertz().stiffness_at(d, r); }
  /// Largest overlap of an impact at speed v, which the pull deepens: the root of
  /// 8/15 E* sqrt(R*) d^{5/2} - 2 pi w R* d = m* v^2 / 2 [m] (Newton from above, where the
  /// convex left side makes it converge monotonically).
  double max_overlap(double m, double r, double v) const {
    const double a = 8.0 / 15.0 * hertz().effective_modulus() * std::sqrt(r);
    const double f_c = pull_off_force(r), e = 0.5 * m * v * v;
    // From the Hertz overlap plus the pull's own (at v = 0): to the right of the root.
    double d = hertz().max_overlap(m, r, v) + std::pow(f_c / a, 2.0 / 3.0);
    for (int i = 0; i < 100 && d > 0.0; ++i) {
      const double g = a * d * d * std::sqrt(d) - f_c * d - e;
      const double next = d - g / (2.5 * a * d * std::sqrt(d) - f_c);
      if (!(next < d)) break;  // converged to rounding
      d = next;
    }
    return d;
  }
  /// Contact duration [s]: the Hertz impact that reaches the same largest overlap, at the speed
  /// sqrt(v^2 + 2 F_c d_max / m*) the pull adds; the pull lengthens the real contact, so this
  /// is a lower bound (the step it sets is safe).
  double contact_duration(double m, double r, double v) const {
    const double d = max_overlap(m, r, v);
    return hertz().contact_duration(m, r, std::sqrt(v * v + 2.0 * pull_off_force(r) * d / m));
  }
  /// Hertz's Rayleigh time [s] (the pull does not change the elastic waves).
  double rayleigh_time(double r, double rho) const { return hertz().rayleigh_time(r, rho); }
  // No restitution_factor: the pull makes the restitution depend on the impact speed, so
  // contact::Restitution cannot be solved for it; give the damping as Viscous{gamma_n}.
};

}  // namespace grains::contact
