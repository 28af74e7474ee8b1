// docs/extending.md, "A couple part": a rolling part of your own in ContactModel's rolling slot.
#include <cmath>
#include <grains/drivers/rolling_sphere.hpp>
#include <stdexcept>
#include <string>

#include "check.hpp"

/// A rolling drag of constant coefficient c [N m s/rad]: the couple -c w_r on body i (w_r the
/// rolling part of omega_i - omega_j), -M on body j. No spring: nothing is stored.
struct RollingDrag {
  double c = 0.0;  ///< [N m s/rad], >= 0

  void validate() const {
    if (!(c >= 0.0) || !std::isfinite(c))
      throw std::invalid_argument("RollingDrag: c must be finite and >= 0 [N m s/rad], got " +
                                  std::to_string(c));
  }
  template <class Archive>
  void checkpoint(Archive& a) const {
    a.param("c", c);
  }

  struct Prepared {
    double c = 0.0;
    template <class V>  // lane by lane: the couple, the rolling angle to keep (none), the energy
    grains::contact::Rolling<V> couple(const grains::contact::RollingInput<V>& in) const {
      return {-c * in.wx, -c * in.wy, -c * in.wz, V(0.0), V(0.0), V(0.0), V(0.0)};
    }
  };
  template <class Normal, class Damping, class Tangential>
  Prepared prepared(const Normal&, const Damping&, const Tangential&) const {
    return {c};
  }
  /// Explicit stability of the drag on a sphere's own moment 2/5 m* R*^2.
  grains::TimeStepLimit time_step_limit(const grains::contact::CoupleScale& s) const {
    const double inertia = 0.4 * s.effective_mass * s.effective_radius * s.effective_radius;
    return {"rolling drag", s.damping_resolution * inertia / c, s.what};
  }
};

int main() {
  // A sphere (R = 1 mm, 2500 kg/m^3) rolling without slip at v0 on a floor: the drag slows its
  // rolling as exp(-t / tau), tau = (I + m R^2) / c = 7/5 m R^2 / c, so it rolls v0 tau in all.
  grains::contact::RollingSetup s;
  const double m = s.density * 4.0 / 3.0 * M_PI * std::pow(s.radius, 3), tau = 0.05;
  const double c = 1.4 * m * s.radius * s.radius / tau;
  s.end_time = 10 * tau;
  const auto r = grains::contact::simulate_rolling_sphere(s, RollingDrag{c});
  check_close("distance", r.distance, s.speed * tau * (1.0 - std::exp(-10.0)), 1e-3);
  check_close("energy balance", 1.0 + r.energy_error, 1.0, 1e-6);
  return failures ? 1 : 0;
}
