#pragma once
// grains::contact::Hertz: the normal elastic force of two elastic spheres (Hertz 1882; Ferraz,
// Eq. 5 without its damping term): F = 4/3 E* sqrt(R*) d^{3/2}, E* = Y / (2 (1 - nu^2)) for two
// bodies of one material (the paper's 2/3 E sqrt(R) with E = Y / (1 - nu^2)); stiffness
// dF/dd = 2 E* sqrt(R* d); stored energy 2/5 F d. A part of grains::ContactModel.
// Validity: elastic spheres, small overlaps (d << R), impacts far below the elastic wave speed.
#include <cmath>
#include <grains/contact/part_types.hpp>
#include <grains/contact/tsuji_restitution.hpp>
#include <grains/core/simd.hpp>
#include <stdexcept>
#include <string>

namespace grains::contact {

struct Hertz {
  static constexpr const char* name = "Hertz";
  double young_modulus = 0.0;  ///< Y [Pa], > 0
  double poisson_ratio = 0.0;  ///< nu, in (-1, 0.5)

  void validate() const {
    if (!(young_modulus > 0.0) || !std::isfinite(young_modulus))
      throw std::invalid_argument(
          "grains::contact::Hertz: young_modulus must be positive and finite [Pa], got " +
          message_number(young_modulus));
    if (!(poisson_ratio > -1.0 && poisson_ratio < 0.5))
      throw std::invalid_argument(
          "grains::contact::Hertz: poisson_ratio must lie in (-1, 0.5), got " +
          message_number(poisson_ratio));
  }
  template <class A>
  void checkpoint(A& a) const {
    a.param("young_modulus", young_modulus);
    a.param("poisson_ratio", poisson_ratio);
  }

  double effective_modulus() const {
    return young_modulus / (2.0 * (1.0 - poisson_ratio * poisson_ratio));
  }
  double shear_modulus() const { return young_modulus / (2.0 * (1.0 + poisson_ratio)); }

  /// Two materials in contact as one equivalent material (grains::Materials): the (Y, nu) whose
  /// one-material formulas give the pair's Hertz modulus, 1/E* = (1 - nu_a^2)/Y_a + (1 -
  /// nu_b^2)/Y_b, and Mindlin's tangential modulus, 1/G* = (2 - nu_a)/G_a + (2 - nu_b)/G_b
  /// (Johnson, Contact Mechanics, 1985, ch. 4 and 7): E*/(4 G*) = (2 - nu)/(2 (1 - nu)) sets nu,
  /// then Y = 2 (1 - nu^2) E*. One material gives itself, unchanged.
  static Hertz mix(const Hertz& a, const Hertz& b) {
    if (a.young_modulus == b.young_modulus && a.poisson_ratio == b.poisson_ratio) return a;
    auto compliance = [](const Hertz& h) {
      return (1.0 - h.poisson_ratio * h.poisson_ratio) / h.young_modulus;
    };
    auto shear_compliance = [](const Hertz& h) {
      return (2.0 - h.poisson_ratio) / h.shear_modulus();
    };
    const double ce = compliance(a) + compliance(b), cg = shear_compliance(a) + shear_compliance(b);
    const double ratio = cg / (4.0 * ce);  // E*/(4 G*), between the two materials' own
    const double nu = 2.0 * (ratio - 1.0) / (2.0 * ratio - 1.0);
    return {2.0 * (1.0 - nu * nu) / ce, nu};
  }

  struct Prepared {
    double hertz = 0.0;      ///< 4/3 E* [Pa]
    double stiffness = 0.0;  ///< 2 E* [Pa]
    template <class V>
    [[gnu::always_inline]] Elastic<V> elastic(V d, V r) const {
      const V a = simd::sqrt(r * d);  // contact radius [m]
      const V f = hertz * a * d;
      return {f, stiffness * a, 0.4 * f * d};
    }
  };
  Prepared prepared() const { return {4.0 / 3.0 * effective_modulus(), 2.0 * effective_modulus()}; }

  double stiffness_at(double d, double r) const {
    return 2.0 * effective_modulus() * std::sqrt(r * d);
  }
  /// Contact duration of an elastic impact, 2.868 (m*^2 / (R* E*^2 v))^{1/5} [s].
  double contact_duration(double m, double r, double v) const {
    const double es = effective_modulus();
    return 2.868 * std::pow(m * m / (r * es * es * v), 0.2);
  }
  /// Largest overlap of an elastic impact, (15 m* v^2 / (16 E* sqrt(R*)))^{2/5} [m].
  double max_overlap(double m, double r, double v) const {
    return std::pow(15.0 * m * v * v / (16.0 * effective_modulus() * std::sqrt(r)), 0.4);
  }
  /// Rayleigh time pi R sqrt(rho / G) / (0.1631 nu + 0.8766) [s] (Thornton; docs/contacts.md).
  double rayleigh_time(double r, double rho) const {
    return M_PI * r * std::sqrt(rho / shear_modulus()) / (0.1631 * poisson_ratio + 0.8766);
  }
  /// alpha of c = alpha sqrt(m* k_n) that gives restitution e (Tsuji et al. 1992; solved).
  double restitution_factor(double e) const { return tsuji_alpha_for_restitution(e); }
};

}  // namespace grains::contact
