#pragma once
// grains::contact::Hooke: a linear normal spring, F = k d, stored energy k d^2 / 2 (Cundall &
// Strack, Geotechnique 29, 47 (1979), doi:10.1680/geot.1979.29.1.47). A part of
// grains::ContactModel. With a viscous damping c = 2 zeta sqrt(m* k) the contact is a damped
// oscillator, x = (v0/w) exp(-zeta w0 t) sin(w t), w0 = sqrt(k/m*), w = w0 sqrt(1 - zeta^2); the
// contact ends when the clamped force k x + c x' reaches 0 (before x does), at
// w t* = pi - atan2(2 zeta sqrt(1 - zeta^2), 1 - 2 zeta^2), with restitution
// e = exp(-zeta w0 t*) (zeta w0 / w sin(w t*) - cos(w t*)).
// Validity: a model choice (k chosen so that overlaps stay a few % of R), not a material law.
#include <cmath>
#include <grains/contact/part_types.hpp>
#include <stdexcept>

namespace grains::contact {

/// Restitution of the clamped linear spring-dashpot at damping ratio zeta in [0, 1) (header).
inline double hooke_restitution(double zeta) {
  const double s = std::sqrt(1.0 - zeta * zeta),
               theta = M_PI - std::atan2(2.0 * zeta * s, 1.0 - 2.0 * zeta * zeta);
  return std::exp(-zeta * theta / s) * (zeta / s * std::sin(theta) - std::cos(theta));
}

struct Hooke {
  static constexpr const char* name = "Hooke";
  double stiffness = 0.0;  ///< k_n [N/m], > 0

  void validate() const {
    if (!(stiffness > 0.0) || !std::isfinite(stiffness))
      throw std::invalid_argument(
          "grains::contact::Hooke: stiffness must be positive and finite [N/m], got " +
          message_number(stiffness));
  }
  template <class A>
  void checkpoint(A& a) const {
    a.param("stiffness", stiffness);
  }

  struct Prepared {
    double k = 0.0;
    template <class V>
    [[gnu::always_inline]] Elastic<V> elastic(V d, V) const {
      return {k * d, V(k), 0.5 * k * d * d};
    }
  };
  Prepared prepared() const { return {stiffness}; }
  /// Two materials (grains::Materials): each body a spring 2 k in series, k = 2 k_a k_b / (k_a +
  /// k_b).
  static Hooke mix(const Hooke& a, const Hooke& b) {
    if (a.stiffness == b.stiffness) return a;
    return {2.0 * a.stiffness / (a.stiffness + b.stiffness) * b.stiffness};
  }

  double stiffness_at(double, double) const { return stiffness; }
  double contact_duration(double m, double, double) const {
    return M_PI * std::sqrt(m / stiffness);
  }
  double max_overlap(double m, double, double v) const { return v * std::sqrt(m / stiffness); }
  /// alpha = 2 zeta of c = alpha sqrt(m* k) with hooke_restitution(zeta) = e (bisection; zeta
  /// < 1 reaches e down to exp(-2) = 0.1353, the critically damped contact).
  double restitution_factor(double e) const {
    if (!(e > 0.1354 && e <= 1.0))
      throw std::invalid_argument(
          "grains::contact::Hooke: restitution must lie in (0.1354, 1] (exp(-2) is the "
          "critically damped contact; for less, give a viscous damping), got " +
          message_number(e));
    double lo = 0.0, hi = 1.0 - 1e-12;
    for (int i = 0; i < 200 && hi - lo > 1e-16; ++i)
      (hooke_restitution(0.5 * (lo + hi)) > e ? lo : hi) = 0.5 * (lo + hi);
    return lo + hi;
  }
};

}  // namespace grains::contact
