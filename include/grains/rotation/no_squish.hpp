#pragma once
// grains::NoSquish: symplectic, time-reversible splitting for rigid-body rotation.
// Miller, Eleftheriou, Pattnaik, Ndirango, Newns, Martyna, "Symplectic quaternion scheme for
// biophysical molecular dynamics", J. Chem. Phys. 116, 8649 (2002), doi:10.1063/1.1473654.
//
// The Hamiltonian H = Σ_k π_k² / (2 I_k) + U(q) in body angular momentum π = I ω_b is split into
// the potential part (a kick, π += ½ Δt τ_b with τ_b = R(q)ᵀ τ_world) and the free rotors
// H_k = π_k² / (2 I_k), each of which the paper integrates exactly (its Eqs. for the conjugate
// momentum p = 2 S(q) (0, π) rotate (q, p) by ζ = h π_k / (2 I_k) in the plane of P_k). In
// terms of π the flow of H_k for a time h is
//   φ = h π_k / I_k,   q ← q ⊗ (cos ½φ, sin ½φ e_k),   π ← rotation of π about e_k by −φ,
// which is the same map (π_k = ½ pᵀ P_k q). One step is kick(½Δt) · rotor sequence
// 3(½Δt) 2(½Δt) 1(Δt) 2(½Δt) 3(½Δt) · kick(½Δt), optionally with the rotor sequence repeated
// `rotor_substeps` times with h/m as in the paper. |q| = 1 exactly in exact arithmetic (only
// unit-quaternion products), symplectic and reversible; second order.
//
// Kick–drift–kick contract: pre_force does kick(½Δt) with τ(t) and the rotors and leaves
// π(t+Δt⁻)/I in ω (the free-rotor velocity, what the forces see); post_force adds the second
// kick with τ(t+Δt). The scheme keeps no state of its own: π is recovered from ω each call.
// Valid for any positive principal moments in any unit system; the sines and cosines are exact
// for any angle; the time-step bound (on the fastest free rotor, see time_step_limit) is one of
// accuracy, not stability.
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

struct NoSquish {
  static constexpr std::string_view name = "nosquish";
  static constexpr bool accepts_slices =
      true;  ///< no per-body state of its own (RotationBatch::first)

  std::size_t rotor_substeps = 1;  ///< m of the paper: repetitions of the rotor sequence with Δt/m
  double max_rotation_per_step =
      1.5;  ///< largest free-rotor angle per step accepted [rad] (accuracy)

  /// Its parameters (compared on load) and state, for checkpoints (grains/io/checkpoint.hpp).
  template <class Archive>
  void checkpoint(Archive& a) const {
    a.param("rotor_substeps", rotor_substeps);
    a.param("max_rotation_per_step", max_rotation_per_step);
  }

  void validate() const {
    if (rotor_substeps < 1 || rotor_substeps > 1000)
      throw std::invalid_argument("grains::NoSquish: rotor_substeps must be in [1, 1000], got " +
                                  std::to_string(rotor_substeps));
    if (!(max_rotation_per_step > 0.0) || !std::isfinite(max_rotation_per_step))
      throw std::invalid_argument(
          "grains::NoSquish: max_rotation_per_step must be positive and "
          "finite, got " +
          message_number(max_rotation_per_step));
  }

  void initialize(const RotationBatch& b, double dt) {
    validate();
    rot::start_unit_batch(b, dt, "NoSquish");
  }

  void pre_force(const RotationBatch& b, double dt) const {
    // The paper's default m = 1 gets its own instantiation: a compile-time trip count of one
    // removes the inner loop that would keep the body loop scalar.
    if (rotor_substeps == 1)
      advance<true>(b, dt);
    else
      advance<false>(b, dt);
  }

  RotationReport post_force(const RotationBatch& b, double dt) const {
    rot::half_kick_body_frame(b, dt);
    return {};
  }

  TimeStepLimit time_step_limit(const RotationBatch& b) const {
    return rot::free_rotor_rate_limit(b, max_rotation_per_step, "NO_SQUISH");
  }

 private:
  template <bool Single>
  void advance(const RotationBatch& b, double dt) const {
    const std::size_t n = b.size;
    const std::size_t m = Single ? 1 : rotor_substeps;
    const double h = dt / static_cast<double>(m);
    GRAINS_VECTORIZE_LOOP
    for (std::size_t i = 0; i < n; ++i) {
      rot::Quat q{b.q0[i], b.q1[i], b.q2[i], b.q3[i]};
      const double ix = b.ix[i], iy = b.iy[i], iz = b.iz[i];
      const rot::Vec3 tb = rot::rotate_inverse(q, {b.tx[i], b.ty[i], b.tz[i]});
      rot::Vec3 p{ix * b.wx[i] + 0.5 * dt * tb.x, iy * b.wy[i] + 0.5 * dt * tb.y,
                  iz * b.wz[i] + 0.5 * dt * tb.z};
      for (std::size_t r = 0; r < m; ++r) {
        rotor_z(q, p, 0.5 * h / iz);
        rotor_y(q, p, 0.5 * h / iy);
        rotor_x(q, p, h / ix);
        rotor_y(q, p, 0.5 * h / iy);
        rotor_z(q, p, 0.5 * h / iz);
      }
      b.q0[i] = q.w;
      b.q1[i] = q.x;
      b.q2[i] = q.y;
      b.q3[i] = q.z;
      b.wx[i] = p.x / ix;
      b.wy[i] = p.y / iy;
      b.wz[i] = p.z / iz;
    }
  }

  // Exact flow of H_k for the time encoded in c = h / I_k: angle φ = c π_k about body axis k.
  GRAINS_INLINE static void rotor_x(rot::Quat& q, rot::Vec3& p, double c) {
    double s, co;
    rot::sincos(0.5 * c * p.x, s, co);
    q = {co * q.w - s * q.x, co * q.x + s * q.w, co * q.y + s * q.z, co * q.z - s * q.y};
    const double cf = co * co - s * s, sf = 2.0 * s * co;
    p = {p.x, cf * p.y + sf * p.z, cf * p.z - sf * p.y};
  }
  GRAINS_INLINE static void rotor_y(rot::Quat& q, rot::Vec3& p, double c) {
    double s, co;
    rot::sincos(0.5 * c * p.y, s, co);
    q = {co * q.w - s * q.y, co * q.x - s * q.z, co * q.y + s * q.w, co * q.z + s * q.x};
    const double cf = co * co - s * s, sf = 2.0 * s * co;
    p = {cf * p.x - sf * p.z, p.y, cf * p.z + sf * p.x};
  }
  GRAINS_INLINE static void rotor_z(rot::Quat& q, rot::Vec3& p, double c) {
    double s, co;
    rot::sincos(0.5 * c * p.z, s, co);
    q = {co * q.w - s * q.z, co * q.x + s * q.y, co * q.y - s * q.x, co * q.z + s * q.w};
    const double cf = co * co - s * s, sf = 2.0 * s * co;
    p = {cf * p.x + sf * p.y, cf * p.y - sf * p.x, p.z};
  }
};

}  // namespace grains
