#pragma once
// Small quaternion and vector helpers for the rotation integrators' batch loops.
//
// Conventions (docs/scene.md, "Rotation"): q = (w, x, y, z) scalar first, maps
// body -> world; product (Eq. 17) q ⊗ p = (q0 p0 − q·p, q0 p + p0 q + q × p); a vector rotates as
// u' = q ⊗ (0, u) ⊗ q* (Eq. 18). Everything is plain inline arithmetic on doubles so that GCC can
// keep the structs in registers and vectorise the loops that call these over structure-of-arrays
// storage (no Eigen expression templates, no branches, no library calls except sqrt).
#include <cmath>
#include <cstdint>
#include <grains/core/vectorize.hpp>

namespace grains::rot {

struct Vec3 {
  double x, y, z;
};

struct Quat {
  double w, x, y, z;
};

inline Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator*(double s, Vec3 a) { return {s * a.x, s * a.y, s * a.z}; }
inline double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

inline Quat operator+(Quat a, Quat b) { return {a.w + b.w, a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Quat operator-(Quat a, Quat b) { return {a.w - b.w, a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Quat operator*(double s, Quat a) { return {s * a.w, s * a.x, s * a.y, s * a.z}; }
inline double dot(Quat a, Quat b) { return a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z; }
inline Quat conj(Quat a) { return {a.w, -a.x, -a.y, -a.z}; }

/// Hamilton product, Eq. 17.
inline Quat mul(Quat a, Quat b) {
  return {
      a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
      a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}

/// q ⊗ (s, v): the product with a quaternion given as scalar and vector parts.
inline Quat mul(Quat a, double s, Vec3 v) { return mul(a, Quat{s, v.x, v.y, v.z}); }

/// Vector part of q* ⊗ p: for q̇ = ½ q ⊗ (0, ω) (Eq. 20) with unit q, 2 vec(q* ⊗ q̇) = ω.
inline Vec3 vec_conj_mul(Quat q, Quat p) {
  return {q.w * p.x - q.x * p.w - q.y * p.z + q.z * p.y,
          q.w * p.y + q.x * p.z - q.y * p.w - q.z * p.x,
          q.w * p.z - q.x * p.y + q.y * p.x - q.z * p.w};
}

/// R(q) v for unit q (Eq. 18 written out: v + 2w (u × v) + 2 u × (u × v)).
GRAINS_INLINE Vec3 rotate(Quat q, Vec3 v) {
  const Vec3 u{q.x, q.y, q.z};
  const Vec3 t = 2.0 * cross(u, v);
  return v + q.w * t + cross(u, t);
}

/// R(q)^T v for unit q: world -> body.
GRAINS_INLINE Vec3 rotate_inverse(Quat q, Vec3 v) { return rotate(conj(q), v); }

/// R(q/|q|)^T v for any non-zero q, without forming the normalised quaternion.
inline Vec3 rotate_inverse_any(Quat q, Vec3 v) {
  const Vec3 u{-q.x, -q.y, -q.z};
  const double n2 = dot(q, q);
  const Vec3 c = cross(u, v);
  // R(q) v |q|^2 = (w^2 - u·u) v + 2 (u·v) u + 2 w (u × v)
  const double s = q.w * q.w - dot(u, u);
  const double inv = 1.0 / n2;
  return inv * (s * v + (2.0 * dot(u, v)) * u + (2.0 * q.w) * c);
}

/// sin and cos of x to about one ulp for |x| up to ~1e5, branch-free so that a loop calling it
/// vectorises (glibc's sin/cos do not without -ffast-math). Cody–Waite reduction by π/2, then
/// Taylor polynomials on [−π/4, π/4] carried past the double-precision truncation point.
GRAINS_INLINE void sincos(double x, double& s, double& c) {
  constexpr double two_over_pi = 0.63661977236758134308;
  // π/2 split in three parts whose products with the quadrant number are exact.
  constexpr double p1 = 1.57079632673412561417e+00;
  constexpr double p2 = 6.07710050630396597660e-11;
  constexpr double p3 = 2.02226624871116645580e-21;
  // Round to nearest by the 1.5·2^52 shift (no nearbyint call, exact for |k| < 2^51).
  constexpr double shifter = 6755399441055744.0;
  const double kd = (x * two_over_pi + shifter) - shifter;
  const double r = ((x - kd * p1) - kd * p2) - kd * p3;
  const double r2 = r * r;
  const double sp =
      r + r * r2 *
              (-1.0 / 6 +
               r2 * (1.0 / 120 +
                     r2 * (-1.0 / 5040 +
                           r2 * (1.0 / 362880 +
                                 r2 * (-1.0 / 39916800 +
                                       r2 * (1.0 / 6227020800 + r2 * (-1.0 / 1307674368000)))))));
  const double cp =
      1.0 +
      r2 * (-0.5 +
            r2 * (1.0 / 24 +
                  r2 * (-1.0 / 720 +
                        r2 * (1.0 / 40320 +
                              r2 * (-1.0 / 3628800 + r2 * (1.0 / 479001600 +
                                                           r2 * (-1.0 / 87178291200 +
                                                                 r2 * (1.0 / 20922789888000))))))));
  const std::int64_t k = static_cast<std::int64_t>(kd);
  const bool swap = (k & 1) != 0;
  const double sa = swap ? cp : sp;
  const double ca = swap ? sp : cp;
  s = (k & 2) != 0 ? -sa : sa;
  c = ((k + 1) & 2) != 0 ? -ca : ca;
}

}  // namespace grains::rot
