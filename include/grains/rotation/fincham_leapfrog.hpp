#pragma once
// grains::FinchamLeapfrog: Fincham's rotational leapfrog in world angular momentum.
// D. Fincham, "Leapfrog rotational algorithms", Mol. Simul. 8, 165 (1992),
// doi:10.1080/08927029208022474 (also Allen & Tildesley, Computer Simulation of Liquids, 2nd ed.,
// Sec. 3.3).
//
// With world angular momentum L at half steps and q at whole steps:
//   L(n+½) = L(n−½) + Δt τ(n)                              (world frame)
//   ω_b(n) = I⁻¹ R(q(n))ᵀ [L(n−½) + ½ Δt τ(n)],  q̇(n) = ½ q(n) ⊗ (0, ω_b(n))
//   q(n+½) = q(n) + ½ Δt q̇(n)                               (predictor)
//   ω_b(n+½) = I⁻¹ R(q(n+½))ᵀ L(n+½),  q̇(n+½) = ½ q(n+½) ⊗ (0, ω_b(n+½))
//   q(n+1) = q(n) + Δt q̇(n+½), then q /= |q|.
// Second order; not symplectic; torque-free it keeps L_world exactly (only q moves), at the price
// of a larger phase error than NO_SQUISH. Explicit: no iteration.
//
// Kick–drift–kick contract: pre_force forms L(n+½) from ω(n) (left in ω by post_force) and
// τ(n), advances q and leaves the free estimate I⁻¹ R(q(n+1))ᵀ L(n+½) in ω; post_force recovers
// L(n+½) = R(q) I ω from it and adds ½ Δt τ(n+1). No state of its own.
// Valid for any positive principal moments in any unit system.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <grains/concepts/rotation_integrator.hpp>
#include <grains/core/time_step_limit.hpp>
#include <grains/rotation/batch_common.hpp>
#include <grains/rotation/quaternion_math.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace grains {

struct FinchamLeapfrog {
  static constexpr std::string_view name = "fincham";
  static constexpr bool accepts_slices =
      true;  ///< no per-body state of its own (RotationBatch::first)

  double max_rotation_per_step = 0.25;  ///< largest free-rotor angle per step accepted [rad]

  /// Its parameters (compared on load) and state, for checkpoints (grains/io/checkpoint.hpp).
  template <class Archive>
  void checkpoint(Archive& a) const {
    a.param("max_rotation_per_step", max_rotation_per_step);
  }

  void validate() const { rot::require_rotation_bound(max_rotation_per_step, "FinchamLeapfrog"); }

  void initialize(const RotationBatch& b, double dt) {
    validate();
    rot::start_unit_batch(b, dt, "FinchamLeapfrog");
  }

  void pre_force(const RotationBatch& b, double dt) const {
    GRAINS_VECTORIZE_LOOP
    for (std::size_t i = 0; i < b.size; ++i) {
      const rot::Quat q{b.q0[i], b.q1[i], b.q2[i], b.q3[i]};
      const double ix = b.ix[i], iy = b.iy[i], iz = b.iz[i];
      const rot::Vec3 w{b.wx[i], b.wy[i], b.wz[i]};
      const rot::Vec3 lw = rot::rotate(q, {ix * w.x, iy * w.y, iz * w.z});
      const rot::Vec3 lh = lw + (0.5 * dt) * rot::Vec3{b.tx[i], b.ty[i], b.tz[i]};
      rot::Quat qh = q + (0.25 * dt) * rot::mul(q, 0.0, w);
      qh = (1.0 / std::sqrt(rot::dot(qh, qh))) * qh;
      const rot::Vec3 lb = rot::rotate_inverse(qh, lh);
      const rot::Vec3 wh{lb.x / ix, lb.y / iy, lb.z / iz};
      rot::Quat qn = q + (0.5 * dt) * rot::mul(qh, 0.0, wh);
      qn = (1.0 / std::sqrt(rot::dot(qn, qn))) * qn;
      const rot::Vec3 ln = rot::rotate_inverse(qn, lh);
      b.q0[i] = qn.w;
      b.q1[i] = qn.x;
      b.q2[i] = qn.y;
      b.q3[i] = qn.z;
      b.wx[i] = ln.x / ix;
      b.wy[i] = ln.y / iy;
      b.wz[i] = ln.z / iz;
    }
  }

  RotationReport post_force(const RotationBatch& b, double dt) const {
    rot::half_kick_body_frame(b, dt);
    return {};
  }

  TimeStepLimit time_step_limit(const RotationBatch& b) const {
    return rot::free_rotor_rate_limit(b, max_rotation_per_step, "Fincham leapfrog");
  }
};

}  // namespace grains
