#pragma once
// Pieces the explicit rotation schemes share: start-up (dt check, unit quaternions), the
// body-frame half kick with the torque, and the free-rotor time-step bound.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <grains/concepts/rotation_integrator.hpp>
#include <grains/core/time_step_limit.hpp>
#include <grains/rotation/quaternion_math.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace grains::rot {

/// Refuses a per-step rotation bound outside (0, 1.5] rad (beyond it no explicit scheme here is
/// accurate, and the implicit one's fixed point stops contracting).
inline void require_rotation_bound(double max_rotation_per_step, std::string_view scheme) {
  if (!(max_rotation_per_step > 0.0) || !(max_rotation_per_step <= 1.5))
    throw std::invalid_argument("grains::" + std::string(scheme) +
                                ": max_rotation_per_step must be in (0, 1.5] rad, got " +
                                message_number(max_rotation_per_step));
}

/// Refuses a non-positive or non-finite dt, then puts every orientation on the unit sphere.
inline void start_unit_batch(const RotationBatch& b, double dt, std::string_view scheme) {
  if (!(dt > 0.0) || !std::isfinite(dt))
    throw std::invalid_argument("grains::" + std::string(scheme) +
                                "::initialize: dt must be positive and finite, got " +
                                message_number(dt));
  for (std::size_t i = 0; i < b.size; ++i) {
    const double inv = 1.0 / std::sqrt(b.q0[i] * b.q0[i] + b.q1[i] * b.q1[i] + b.q2[i] * b.q2[i] +
                                       b.q3[i] * b.q3[i]);
    b.q0[i] *= inv;
    b.q1[i] *= inv;
    b.q2[i] *= inv;
    b.q3[i] *= inv;
  }
}

/// ω_b += ½ Δt I⁻¹ R(q)ᵀ τ_world: the torque half kick of a splitting scheme, in the body frame
/// (the body angular momentum changes by the rotated torque; no gyroscopic term in a kick).
inline void half_kick_body_frame(const RotationBatch& b, double dt) {
  GRAINS_VECTORIZE_LOOP
  for (std::size_t i = 0; i < b.size; ++i) {
    const Quat q{b.q0[i], b.q1[i], b.q2[i], b.q3[i]};
    const Vec3 tb = rotate_inverse(q, {b.tx[i], b.ty[i], b.tz[i]});
    b.wx[i] += 0.5 * dt * tb.x / b.ix[i];
    b.wy[i] += 0.5 * dt * tb.y / b.iy[i];
    b.wz[i] += 0.5 * dt * tb.z / b.iz[i];
  }
}

/// The step bound set by the fastest body: max_dt = max_rotation_per_step / max_i rate(i), with
/// rate(i) [rad/s] the scheme's rate of body i; `term` names the bound and `what` the rate in the
/// detail line. No rotating body: no limit.
template <class Rate>
TimeStepLimit fastest_rate_limit(const RotationBatch& b, double max_rotation_per_step,
                                 std::string term, std::string_view what, Rate&& rate) {
  double worst = 0.0;
  std::size_t at = 0;
  for (std::size_t i = 0; i < b.size; ++i) {
    const double r = rate(i);
    if (r > worst) {
      worst = r;
      at = i;
    }
  }
  TimeStepLimit limit;
  limit.term = std::move(term) + " <= " + message_number(max_rotation_per_step) + " rad";
  if (worst > 0.0) {
    limit.max_dt = max_rotation_per_step / worst;
    std::ostringstream os;
    os << "body " << at << " has " << what << " = " << worst << " rad/s";
    limit.detail = os.str();
  } else {
    limit.detail = "no body rotates";
  }
  return limit;
}

/// The step bound of schemes that divide body angular momentum by each moment (ω_k = π_k / I_k):
/// splitting or rotation errors can feed any part of π into π_k, so the rate that sets the error
/// is the fastest free rotor's, not |ω|. Torque-free, π_k² ≤ min(|π|², 2E I_k), so the rate is
/// bounded by min(|π|, √(2E I_min)) / I_min (≥ |ω|, and ≫ |ω| for a needle).
inline TimeStepLimit free_rotor_rate_limit(const RotationBatch& b, double max_rotation_per_step,
                                           std::string_view scheme) {
  return fastest_rate_limit(b, max_rotation_per_step,
                            "rotation (" + std::string(scheme) + "): fastest free-rotor rate * dt",
                            "min(|I omega|, sqrt(2 E I_min)) / I_min", [&](std::size_t i) {
                              const double px = b.ix[i] * b.wx[i], py = b.iy[i] * b.wy[i],
                                           pz = b.iz[i] * b.wz[i];
                              const double imin = std::min({b.ix[i], b.iy[i], b.iz[i]});
                              const double p = std::sqrt(px * px + py * py + pz * pz);
                              const double e2 = px * b.wx[i] + py * b.wy[i] + pz * b.wz[i];
                              return std::min(p, std::sqrt(e2 * imin)) / imin;
                            });
}

}  // namespace grains::rot
