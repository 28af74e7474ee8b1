#pragma once
// Rotation of isotropic bodies (I1 = I2 = I3, e.g. grains::Sphere): Euler's equations reduce to
// I ω̇ = τ in the world frame (the gyroscopic term ω × Iω vanishes), so no quaternion iteration
// is needed. Kick: ω_world += h τ / I. Drift: the world ω is constant between kicks, so the
// orientation turns exactly by q ← exp(½ h ω_world) ⊗ q, i.e. by the angle |ω| h about ω̂.
// Exact to rounding for |ω| h ≤ 64 rad (far beyond any stable DEM step) and any scale;
// vectorised over bodies (no branch, no square root, no libm call).
#include <cstddef>
#include <grains/rotation/quaternion_math.hpp>
#include <grains/state/body_arrays.hpp>

namespace grains::rot {

/// ω_world += h τ_world / I of body i (isotropic: ix is the moment) [rad/s]; returns the new ω.
GRAINS_INLINE Vec3 kick_world_omega(BodyArrays& b, std::size_t i, double h) {
  const double s = h / b.ix[i];
  const Vec3 w{b.owx[i] + s * b.tx[i], b.owy[i] + s * b.ty[i], b.owz[i] + s * b.tz[i]};
  b.owx[i] = w.x;
  b.owy[i] = w.y;
  b.owz[i] = w.z;
  return w;
}

/// The kick alone, for every body; without torques from anything but fields the body-frame copy
/// is left for the next turn to set.
inline void isotropic_kick(BodyArrays& b, double h, std::size_t first, std::size_t last) {
  GRAINS_VECTORIZE_LOOP
  for (std::size_t i = first; i < last; ++i) kick_world_omega(b, i, h);
}
inline void isotropic_kick(BodyArrays& b, double h) { isotropic_kick(b, h, 0, b.size()); }

/// 1 + Σ_k c[k] t^(k+1) by Horner's rule.
template <std::size_t N>
GRAINS_INLINE double even_series(double t, const double (&c)[N]) {
  double p = 0.0;
  for (std::size_t k = N; k-- > 0;) p = t * (c[k] + p);
  return 1.0 + p;
}

/// sin(y)/y as a function of t = y², to rounding for t ≤ 1 (Taylor series through y^20).
GRAINS_INLINE double even_sinc(double t) {
  constexpr double c[] = {-1.0 / 6,
                          1.0 / 120,
                          -1.0 / 5040,
                          1.0 / 362880,
                          -1.0 / 39916800,
                          1.0 / 6227020800,
                          -1.0 / 1307674368000,
                          1.0 / 355687428096000,
                          -1.0 / 121645100408832000,
                          1.0 / 51090942171709440000.0};
  return even_series(t, c);
}

/// cos(y) as a function of t = y², to rounding for t ≤ 1 (Taylor series through y^20).
GRAINS_INLINE double even_cos(double t) {
  constexpr double c[] = {-1.0 / 2,
                          1.0 / 24,
                          -1.0 / 720,
                          1.0 / 40320,
                          -1.0 / 3628800,
                          1.0 / 479001600,
                          -1.0 / 87178291200,
                          1.0 / 20922789888000,
                          -1.0 / 6402373705728000,
                          1.0 / 2432902008176640000.0};
  return even_series(t, c);
}

/// The first half of a step: ω_world += h τ / I, then every body turns by the exact exponential of
/// its world ω over dt and gets its body-frame ω (one pass over the bodies; h = 0: the turn alone).
inline void isotropic_kick_drift(BodyArrays& b, double h, double dt, std::size_t first,
                                 std::size_t last) {
  GRAINS_VECTORIZE_LOOP
  for (std::size_t i = first; i < last; ++i) {
    const Vec3 w = kick_world_omega(b, i, h);
    // Half angle x = ½ |ω| dt. cos x and sin(x)/x are even, so they are computed from x² alone
    // (no square root, which would keep the loop scalar): Taylor series at y = x / 32, then five
    // doublings, cos 2y = 1 − 2 y² sinc² y and sinc 2y = sinc y cos y.
    double y2 = (0.25 / 1024.0) * dt * dt * dot(w, w);
    double sinc = even_sinc(y2), cosx = even_cos(y2);
    for (int d = 0; d < 5; ++d) {
      const double c2 = 1.0 - 2.0 * y2 * sinc * sinc;
      sinc *= cosx;
      cosx = c2;
      y2 *= 4.0;
    }
    const double k = 0.5 * dt * sinc;
    const Quat dq{cosx, k * w.x, k * w.y, k * w.z};
    Quat q = mul(dq, Quat{b.q0[i], b.q1[i], b.q2[i], b.q3[i]});
    // dq and q are unit to rounding; one Newton step towards |q| = 1 stops the rounding drift.
    q = (0.5 * (3.0 - dot(q, q))) * q;
    const Vec3 wb = rotate_inverse(q, w);
    b.q0[i] = q.w;
    b.q1[i] = q.x;
    b.q2[i] = q.y;
    b.q3[i] = q.z;
    b.wx[i] = wb.x;
    b.wy[i] = wb.y;
    b.wz[i] = wb.z;
  }
}
inline void isotropic_kick_drift(BodyArrays& b, double h, double dt) {
  isotropic_kick_drift(b, h, dt, 0, b.size());
}

/// The second half kick, ω_world += h τ / I, and the body-frame ω from it (one pass).
inline void isotropic_kick_sync(BodyArrays& b, double h, std::size_t first, std::size_t last) {
  GRAINS_VECTORIZE_LOOP
  for (std::size_t i = first; i < last; ++i) {
    const Vec3 w = kick_world_omega(b, i, h);
    const Vec3 wb = rotate_inverse(Quat{b.q0[i], b.q1[i], b.q2[i], b.q3[i]}, w);
    b.wx[i] = wb.x;
    b.wy[i] = wb.y;
    b.wz[i] = wb.z;
  }
}
inline void isotropic_kick_sync(BodyArrays& b, double h) { isotropic_kick_sync(b, h, 0, b.size()); }

}  // namespace grains::rot
