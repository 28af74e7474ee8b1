#pragma once
// grains::contact::CoulombSpring: a linear tangential spring with a Coulomb limit (Cundall &
// Strack, Geotechnique 29, 47 (1979), doi:10.1680/geot.1979.29.1.47): F_t = -k_t s - c_t v_t,
// k_t = stiffness_ratio k_n, c_t the normal damping's form at k_t; when |F_t| > mu |F_n| the force
// is mu |F_n| along it and the spring is reset to s = -F_t / k_t (gross sliding). Stored energy
// k_t s^2 / 2. A part of grains::ContactModel. Validity: a model choice; k_t / k_n = 2/7 makes the
// tangential and normal oscillations of a sphere equally fast (Schafer et al. 1996).
#include <cmath>
#include <grains/contact/part_types.hpp>
#include <grains/core/simd.hpp>
#include <stdexcept>

namespace grains::contact {

struct CoulombSpring {
  double friction = 0.0;               ///< mu, in [0, 1e6]
  double stiffness_ratio = 2.0 / 7.0;  ///< k_t / k_n, > 0

  void validate() const {
    if (!(friction >= 0.0) || !(friction <= 1e6))
      throw std::invalid_argument(
          "grains::contact::CoulombSpring: friction must lie in [0, 1e6], got " +
          message_number(friction));
    if (!(stiffness_ratio > 0.0) || !std::isfinite(stiffness_ratio))
      throw std::invalid_argument(
          "grains::contact::CoulombSpring: stiffness_ratio must be positive, got " +
          message_number(stiffness_ratio));
  }
  template <class A>
  void checkpoint(A& a) const {
    a.param("friction", friction);
    a.param("stiffness_ratio", stiffness_ratio);
  }

  /// Two materials (grains::Materials): the mean friction and stiffness ratio (a convention).
  static CoulombSpring mix(const CoulombSpring& a, const CoulombSpring& b) {
    return {pair_mean(a.friction, b.friction), pair_mean(a.stiffness_ratio, b.stiffness_ratio)};
  }

  struct Prepared {
    double mu = 0.0, ratio = 0.0, damping_ratio = 0.0;
    bool active() const { return mu > 0.0; }
    template <class V>
    [[gnu::always_inline]] Tangential<V> force(const TangentialInput<V>& in) const {
      using simd::select;
      const V k = ratio * in.stiffness, c = damping_ratio * in.damping,
              limit = mu * in.normal_force;
      V fx = -k * in.sx - c * in.vx, fy = -k * in.sy - c * in.vy, fz = -k * in.sz - c * in.vz;
      const V f2 = fx * fx + fy * fy + fz * fz;
      const auto sliding = f2 > limit * limit;
      const V cap = select(sliding, limit / simd::sqrt(select(sliding, f2, V(1.0))), V(1.0));
      fx *= cap, fy *= cap, fz *= cap;
      const V sx = select(sliding, -fx / k, in.sx), sy = select(sliding, -fy / k, in.sy),
              sz = select(sliding, -fz / k, in.sz);
      return {fx, fy, fz, sx, sy, sz, 0.5 * k * (sx * sx + sy * sy + sz * sz)};
    }
  };
  template <class Normal, class Damping>
  Prepared prepared(const Normal&, const Damping& d) const {
    return {friction, stiffness_ratio, d.ratio_factor(stiffness_ratio)};
  }
};

}  // namespace grains::contact
