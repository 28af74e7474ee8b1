#pragma once
// grains::ExplicitEuler: the cheap first-order baseline (forward Euler on Euler's equations and on
// the quaternion kinematics, then q /= |q|), as used by some GPU DEM codes.
//   ω̇_b = I⁻¹ [τ_b − ω_b × (I ω_b)]   (Euler's equations, paper Eq. 14), τ_b = R(q)ᵀ τ_world
//   q(n+1) = normalise(q(n) + ½ Δt q(n) ⊗ (0, ω_b(n)))   (Eq. 20)
//   ω_b(n+1) = ω_b(n) + Δt ω̇_b(n)
// First order: the energy of a free asymmetric top grows linearly in time at a rate ∝ Δt. Only a
// baseline for the speed-against-error comparison, never the right choice for production runs.
//
// Kick–drift–kick contract: the whole step happens in pre_force with τ(n) (so the forces see
// ω(n+1)); post_force does nothing. No state of its own.
#include <cmath>
#include <cstddef>
#include <grains/concepts/rotation_integrator.hpp>
#include <grains/core/time_step_limit.hpp>
#include <grains/rotation/batch_common.hpp>
#include <grains/rotation/quaternion_math.hpp>
#include <stdexcept>
#include <string>
#include <string_view>

namespace grains {

struct ExplicitEuler {
  static constexpr std::string_view name = "euler";
  static constexpr bool accepts_slices =
      true;  ///< no per-body state of its own (RotationBatch::first)

  double max_rotation_per_step = 0.1;  ///< largest |ω| Δt accepted [rad] (first order: keep small)

  /// Its parameters (compared on load) and state, for checkpoints (grains/io/checkpoint.hpp).
  template <class Archive>
  void checkpoint(Archive& a) const {
    a.param("max_rotation_per_step", max_rotation_per_step);
  }

  void validate() const { rot::require_rotation_bound(max_rotation_per_step, "ExplicitEuler"); }

  void initialize(const RotationBatch& b, double dt) {
    validate();
    rot::start_unit_batch(b, dt, "ExplicitEuler");
  }

  void pre_force(const RotationBatch& b, double dt) const {
    GRAINS_VECTORIZE_LOOP
    for (std::size_t i = 0; i < b.size; ++i) {
      const rot::Quat q{b.q0[i], b.q1[i], b.q2[i], b.q3[i]};
      const double ix = b.ix[i], iy = b.iy[i], iz = b.iz[i];
      const rot::Vec3 w{b.wx[i], b.wy[i], b.wz[i]};
      const rot::Vec3 tb = rot::rotate_inverse(q, {b.tx[i], b.ty[i], b.tz[i]});
      const rot::Vec3 wd{(tb.x + (iy - iz) * w.y * w.z) / ix, (tb.y + (iz - ix) * w.z * w.x) / iy,
                         (tb.z + (ix - iy) * w.x * w.y) / iz};
      rot::Quat qn = q + (0.5 * dt) * rot::mul(q, 0.0, w);
      qn = (1.0 / std::sqrt(rot::dot(qn, qn))) * qn;
      b.q0[i] = qn.w;
      b.q1[i] = qn.x;
      b.q2[i] = qn.y;
      b.q3[i] = qn.z;
      b.wx[i] = w.x + dt * wd.x;
      b.wy[i] = w.y + dt * wd.y;
      b.wz[i] = w.z + dt * wd.z;
    }
  }

  RotationReport post_force(const RotationBatch&, double) const { return {}; }

  TimeStepLimit time_step_limit(const RotationBatch& b) const {
    return rot::fastest_rate_limit(
        b, max_rotation_per_step, "rotation (explicit Euler): |omega| dt", "|omega|",
        [&](std::size_t i) {
          return std::sqrt(b.wx[i] * b.wx[i] + b.wy[i] * b.wy[i] + b.wz[i] * b.wz[i]);
        });
  }
};

}  // namespace grains
