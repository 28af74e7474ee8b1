#pragma once
// Restitution of a Hertz contact with Tsuji-type damping, and its inverse.
//
// Law (Tsuji, Tanaka, Ishida, Powder Technol. 71, 239 (1992), doi:10.1016/0032-5910(92)88030-L):
//   m* d''(t) = -K d^{3/2} - c(d) d'(t),  K = 4/3 E* sqrt(R*),  c = alpha sqrt(m* k_n),
//   k_n = dF/dd = 2 E* sqrt(R* d),
// with the total normal force clamped at zero (a contact pushes, never pulls). Scaling
// d = d0 x, t = t0 tau with d0 = (m* v^2 / K)^{2/5}, t0 = d0 / v gives
//   x'' = min(0, -x^{3/2} - beta x^{1/4} x'),  beta = alpha sqrt(3/2),  x(0) = 0, x'(0) = 1,
// with no parameter but beta, so the restitution e = -x'(end) depends on alpha alone, not on the
// impact speed, the masses, radii or stiffness (Tsuji et al. 1992; the clamp only moves the end of
// the contact to where the force reaches zero). e(alpha) is found here by integrating this
// dimensionless collision once with classical Runge-Kutta (step 1e-3 of the undamped contact
// time scale; tests check the simulated restitution against the request within 1 %), and
// inverted by bisection. Valid for any e in (0, 1].
#include <cmath>
#include <grains/core/message_number.hpp>
#include <stdexcept>
#include <string>

namespace grains::contact {

/// Restitution coefficient of a Hertz impact with Tsuji damping coefficient alpha (>= 0).
inline double tsuji_restitution(double alpha) {
  if (!(alpha >= 0.0) || !std::isfinite(alpha))
    throw std::invalid_argument(
        "grains::contact::tsuji_restitution: alpha must be finite and >= 0");
  if (alpha == 0.0) return 1.0;
  const double beta = alpha * std::sqrt(1.5);
  auto accel = [beta](double x, double v) {
    const double xp = x > 0.0 ? x : 0.0;
    const double f = -xp * std::sqrt(xp) - beta * std::sqrt(std::sqrt(xp)) * v;
    return f < 0.0 ? f : 0.0;
  };
  // The undamped contact lasts about 3.2 time units; over-damped ones decay on a scale ~ beta.
  const double h = 1e-3;
  const long max_steps = static_cast<long>((20.0 + 20.0 * beta * beta) / h);
  double x = 0.0, v = 1.0;
  for (long n = 0; n < max_steps; ++n) {
    const double k1x = v, k1v = accel(x, v);
    const double k2x = v + 0.5 * h * k1v, k2v = accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
    const double k3x = v + 0.5 * h * k2v, k3v = accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
    const double k4x = v + h * k3v, k4v = accel(x + h * k3x, v + h * k3v);
    const double xn = x + h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double vn = v + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (n > 0 && xn <= 0.0) {
      const double s = x / (x - xn);  // linear interpolation to x = 0
      return -(v + s * (vn - v));
    }
    // Restitution phase with the force clamped to zero: the spheres leave at constant speed.
    if (vn < 0.0 && xn > 0.0 && -xn * std::sqrt(xn) - beta * std::sqrt(std::sqrt(xn)) * vn >= 0.0)
      return -vn;
    x = xn;
    v = vn;
  }
  return 0.0;  // never separated within the horizon: restitution below resolution
}

/// The Tsuji damping coefficient alpha that gives restitution e in (0, 1] (inverse of the above).
inline double tsuji_alpha_for_restitution(double e) {
  if (!(e > 0.0 && e <= 1.0))
    throw std::invalid_argument(
        "grains::contact::tsuji_alpha_for_restitution: e must lie in "
        "(0, 1], got " +
        message_number(e));
  if (e == 1.0) return 0.0;
  // The bisection integrates the collision some 40 times; a scene asks for the same e at each
  // setup of its law (every realization of a run, every time-step limit): each thread keeps its
  // last answer, a pure function of e, so the value is the same bits either way.
  thread_local double last_e = 0.0, last_alpha = 0.0;  // e = 0 is never valid: no answer yet
  if (e == last_e) return last_alpha;
  double lo = 0.0, hi = 1.0;
  while (tsuji_restitution(hi) > e) {
    lo = hi;
    hi *= 2.0;
    if (hi > 1e4)
      throw std::invalid_argument("grains::contact::tsuji_alpha_for_restitution: e = " +
                                  message_number(e) + " is too small to resolve; use e >= 1e-3");
  }
  for (int it = 0; it < 60 && hi - lo > 1e-10 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (tsuji_restitution(mid) > e ? lo : hi) = mid;
  }
  last_e = e;
  last_alpha = 0.5 * (lo + hi);
  return last_alpha;
}

}  // namespace grains::contact
