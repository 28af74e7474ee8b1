#pragma once
// grains::ImplicitQuaternionLeapfrog: the reference paper's rotation integrator (its section 2.3):
// an implicit leapfrog on quaternion velocities, after Rapaport, "The Art of Molecular Dynamics
// Simulation", 2nd ed., ch. 8 (Cambridge UP 2004, doi:10.1017/CBO9780511816581) and Omelyan,
// Comput. Phys. 12, 97 (1998), doi:10.1063/1.168642.
//
// Equations (numbers of the paper, docs/scene.md, "Rotation"):
//   Euler (14)   ω̇_b = I⁻¹ [τ_b − ω_b × (I ω_b)],            τ_b = R(q)ᵀ τ_world
//   (20)         q̇ = ½ q ⊗ (0, ω_b)     ⇔  ω_b = 2 vec(q* ⊗ q̇)
//   (21)         q̈ = ½ q ⊗ (−2 Σ q̇m², ω̇_b)   (−2 Σ q̇m² = −½ |ω_b|² when (20) holds)
//   (22)         q̇(n+½) = q̇(n−½) + Δt q̈(n)
//   (23)         q̇(n) = ½ [q̇(n+½) + q̇(n−½)]
//   (24)         q(n+1) = q(n) + Δt q̇(n+½)
// Steps 2–4 of the paper's fixed point need only the vector part of q* ⊗ q̇(n): substituting (22)
// into (23) and (20) gives ω_b(n) = ω_pred + ½ Δt |q|² ω̇_b(ω_b(n)) with ω_pred = 2 vec(q* ⊗
// q̇(n−½)) (step 1). We iterate that 3-vector equation (the scalar part of (21) does not feed back
// into ω_b), then form q̈ and q̇(n+½) once: the same iterates as the paper's loop, at a fraction
// of the cost. It converges when ½ Δt |∂ω̇/∂ω| < 1, i.e. for ½ Δt |ω| max|I_j − I_k|/I_i < 1.
//
// Mapping onto the kick–drift–kick contract: post_force at level n = steps 1–5 with τ(n), writes
// ω_b(n); pre_force = step 6 plus the norm treatment, and leaves the step-1 estimate
// 2 vec(q(n+1)* ⊗ q̇(n+½)) in ω for the force evaluation; initialize builds q̇(½) from ω(0),
// τ(0) (q̇(0) from (20), then half of (22)).
//
// Norm treatment (docs/rotation.md has the measurements). The discrete scheme does not keep
// |q| = 1, and its radial mode σ = q·q̇/|q|² is weakly unstable (it grows by 1 + Δt²|ω|²/4 per
// step), which rescales the drift and the recovered ω. NormTreatment::cayley_drift (the
// default) keeps what Eq. 24 moves along — the tangential part of q̇(n+½), i.e. the body-frame
// velocity ν = 2 vec(q(n)* ⊗ q̇(n+½)) — and replaces the straight step by the unit-norm Cayley
// chord in the same direction,
//     u = ¼ Δt ν,   q(n+1) = q(n) ⊗ (1 − |u|², 2u) / (1 + |u|²)   (|q(n+1)| = 1 exactly),
// which agrees with Eq. 24 to O(Δt²) per step (turn angle 4 atan(¼ Δt |ν|) = Δt|ν| (1 −
// Δt²|ν|²/48)), and re-expresses q̇(n+½) = ½ q(n+1) ⊗ (0, ν) at the new orientation (the radial part
// dropped). Then |q| = 1 to rounding, step 1 of the next level recovers ν exactly, and the ω
// recursion becomes ω(n+1) = ω(n) + ½ Δt [ω̇(n) + ω̇(n+1)] in the body frame: the trapezoidal rule,
// which is conjugate to the implicit midpoint rule and so keeps the free body's quadratic
// invariants (energy, |L|²) to O(Δt²) without drift. It needs no square root, so the drift
// vectorises. Since q̇(n+½) is then always ½ q ⊗ (0, ν), the scheme stores ν itself (three numbers,
// not four): step 1 is ω_pred = ν, Eqs. 21–22 projected on the tangent space are ν ← ν + Δt ω̇(n)
// (q* ⊗ q = 1; the radial part of q̈, −¼ |ω|² q, is the part the drift drops), and the drift
// needs no quaternion velocity. Same scheme, same iterates, about a fifth fewer operations.
// The other treatments are there to measure the trap: none (the paper as printed), renormalize
// (normalise q alone, the common practice) and project_velocity (normalise q and remove the
// radial part of q̇(n) from q̇(n+½)).
//
// Validity: second order in Δt; |ω| Δt ≤ max_rotation_per_step (0.5 rad by default, where three
// iterations reach 1e-12); body frame = principal axes; I_i > 0 in any unit system (no absolute
// thresholds anywhere).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/concepts/rotation_integrator.hpp>
#include <grains/core/aligned_vector.hpp>
#include <grains/core/time_step_limit.hpp>
#include <grains/rotation/batch_common.hpp>
#include <grains/rotation/quaternion_math.hpp>
#include <grains/state/body_arrays.hpp>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>

namespace grains {

/// How the fixed point of steps 2–4 is ended.
enum class IterationMode {
  tolerance,  ///< each body iterates until the estimated error of its ω ≤ tolerance |ω|, at most
              ///< max_iterations
  fixed,  ///< exactly fixed_iterations; bodies still above tolerance are reported
};

/// What keeps the quaternion on the unit sphere (see the header comment and docs/rotation.md).
enum class NormTreatment {
  cayley_drift,      ///< unit-norm Cayley chord along the tangential q̇ (bounded energy error)
  none,              ///< Eq. 24 as printed: |q| drifts
  renormalize,       ///< q /= |q| after Eq. 24, q̇ untouched (the common practice; the trap)
  project_velocity,  ///< q /= |q| after Eq. 24 and the radial part of q̇(n) removed from q̇(n+½)
};

/// The scheme's own state across steps, per body: with NormTreatment::cayley_drift the body-frame
/// half-step velocity ν(n+½) = 2 vec(q* ⊗ q̇(n+½)) [rad/s] in v*; with the other treatments the
/// quaternion velocity q̇(n+½) [1/s] in d* (its radial part is not zero there).
struct QuaternionRateState {
  AlignedVector<double> vx, vy, vz;
  AlignedVector<double> d0, d1, d2, d3;
  std::size_t size() const { return vx.empty() ? d0.size() : vx.size(); }
};

struct ImplicitQuaternionLeapfrog {
  static constexpr std::string_view name = "iqa";
  static constexpr bool accepts_slices = true;  ///< its state is read at RotationBatch::first + i

  double tolerance = 1e-12;         ///< estimated relative error of ω_b that ends the loop [1]
  std::size_t max_iterations = 20;  ///< cap in IterationMode::tolerance; hitting it is reported
  IterationMode mode = IterationMode::tolerance;
  std::size_t fixed_iterations = 3;  ///< count in IterationMode::fixed
  NormTreatment norm = NormTreatment::cayley_drift;
  double max_rotation_per_step =
      0.5;                      ///< largest |ω| Δt (times the gyroscopic factor) accepted [rad]
  QuaternionRateState state{};  ///< q̇(n+½), sized by initialize (not an option)

  /// Its parameters (compared on load) and state, for checkpoints (grains/io/checkpoint.hpp).
  template <class Archive>
  void checkpoint(Archive& a) {
    a.param("tolerance", tolerance);
    a.param("max_iterations", max_iterations);
    a.param("mode", mode);
    a.param("fixed_iterations", fixed_iterations);
    a.param("norm", norm);
    a.param("max_rotation_per_step", max_rotation_per_step);
    for (auto* v : {&state.vx, &state.vy, &state.vz, &state.d0, &state.d1, &state.d2, &state.d3})
      a.state("rate", *v);
  }

  void validate() const {
    if (!(tolerance > 0.0) || !(tolerance < 1.0))
      throw std::invalid_argument(
          "grains::ImplicitQuaternionLeapfrog: tolerance must be in (0, 1), "
          "got " +
          message_number(tolerance));
    if (max_iterations < 1 || max_iterations > 1000)
      throw std::invalid_argument(
          "grains::ImplicitQuaternionLeapfrog: max_iterations must be in "
          "[1, 1000], got " +
          std::to_string(max_iterations));
    if (fixed_iterations < 1 || fixed_iterations > 1000)
      throw std::invalid_argument(
          "grains::ImplicitQuaternionLeapfrog: fixed_iterations must be "
          "in [1, 1000], got " +
          std::to_string(fixed_iterations));
    // The fixed point contracts only for ½ Δt |∂ω̇/∂ω| < 1: a bound of 1.5 rad keeps it with
    // margin (and the drift's turn angle 4 atan(Δt|ν|/4) within 1.4 rad).
    if (!(max_rotation_per_step > 0.0) || !(max_rotation_per_step <= 1.5))
      throw std::invalid_argument(
          "grains::ImplicitQuaternionLeapfrog: max_rotation_per_step must "
          "be in (0, 1.5] rad, got " +
          message_number(max_rotation_per_step));
  }

  void initialize(const RotationBatch& b, double dt) {
    validate();
    require_dt(dt, "initialize");
    const std::size_t n = b.size;
    const bool tangent = norm == NormTreatment::cayley_drift;
    for (auto* v : {&state.vx, &state.vy, &state.vz}) v->assign(tangent ? n : 0, 0.0);
    for (auto* v : {&state.d0, &state.d1, &state.d2, &state.d3}) v->assign(tangent ? 0 : n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      // The scheme's invariant is |q| = 1 at whole steps; start there.
      rot::Quat q{b.q0[i], b.q1[i], b.q2[i], b.q3[i]};
      q = (1.0 / std::sqrt(rot::dot(q, q))) * q;
      b.q0[i] = q.w;
      b.q1[i] = q.x;
      b.q2[i] = q.y;
      b.q3[i] = q.z;
      const rot::Vec3 w{b.wx[i], b.wy[i], b.wz[i]};
      const rot::Vec3 tb = rot::rotate_inverse(q, {b.tx[i], b.ty[i], b.tz[i]});
      const rot::Vec3 wd = euler_rhs(w, tb, b.ix[i], b.iy[i], b.iz[i]);
      if (tangent) {
        // ν(½) = 2 vec(q* ⊗ q̇(½)) with q̇(½) = q̇(0) + ½ Δt q̈(0): ω(0) + ½ Δt ω̇(0).
        state.vx[i] = w.x + 0.5 * dt * wd.x;
        state.vy[i] = w.y + 0.5 * dt * wd.y;
        state.vz[i] = w.z + 0.5 * dt * wd.z;
      } else {
        const rot::Quat qd = 0.5 * rot::mul(q, 0.0, w);
        const rot::Quat qdd = 0.5 * rot::mul(q, -0.5 * rot::dot(w, w), wd);
        const rot::Quat half = qd + (0.5 * dt) * qdd;
        state.d0[i] = half.w;
        state.d1[i] = half.x;
        state.d2[i] = half.y;
        state.d3[i] = half.z;
      }
    }
  }

  void pre_force(const RotationBatch& b, double dt) {
    require_state(b, "pre_force");
    switch (norm) {
      case NormTreatment::cayley_drift:
        drift_tangent(b, dt);
        break;
      case NormTreatment::none:
        drift<NormTreatment::none>(b, dt);
        break;
      case NormTreatment::renormalize:
        drift<NormTreatment::renormalize>(b, dt);
        break;
      case NormTreatment::project_velocity:
        drift<NormTreatment::project_velocity>(b, dt);
        break;
    }
  }

  /// After post_force: the body-frame angular velocity the next drift turns body i with
  /// (nu(n + 1/2) = 2 vec(q(n)* q-dot(n + 1/2))) [rad/s].
  Eigen::Vector3d half_step_omega(const BodyArrays& b, std::size_t i) const {
    if (norm == NormTreatment::cayley_drift) return {state.vx[i], state.vy[i], state.vz[i]};
    const rot::Quat q{b.q0[i], -b.q1[i], -b.q2[i], -b.q3[i]};
    const rot::Quat r = rot::mul(q, rot::Quat{state.d0[i], state.d1[i], state.d2[i], state.d3[i]});
    return {2.0 * r.x, 2.0 * r.y, 2.0 * r.z};
  }

  /// After post_force: body i's angular velocity changed by dw [rad/s, body frame] (an impulse at
  /// level n, e.g. the stiff damping's, docs/contacts.md): omega(n) and the half-step rate the next
  /// drift uses, alike (as a torque at level n would change both).
  void add_angular_velocity(BodyArrays& b, std::size_t i, double dwx, double dwy, double dwz) {
    b.wx[i] += dwx;
    b.wy[i] += dwy;
    b.wz[i] += dwz;
    if (norm == NormTreatment::cayley_drift) {
      state.vx[i] += dwx;
      state.vy[i] += dwy;
      state.vz[i] += dwz;
    } else {  // q-dot(n + 1/2) += 1/2 q(n) (0, dw)
      const rot::Quat dq = 0.5 * rot::mul(rot::Quat{b.q0[i], b.q1[i], b.q2[i], b.q3[i]}, 0.0,
                                          rot::Vec3{dwx, dwy, dwz});
      state.d0[i] += dq.w;
      state.d1[i] += dq.x;
      state.d2[i] += dq.y;
      state.d3[i] += dq.z;
    }
  }

  RotationReport post_force(const RotationBatch& b, double dt) {
    require_state(b, "post_force");
    const bool fixed = mode == IterationMode::fixed;
    switch (norm) {
      case NormTreatment::cayley_drift:
        return fixed ? kick<true, Rate::tangent>(b, dt) : kick<false, Rate::tangent>(b, dt);
      case NormTreatment::none:
        return fixed ? kick<true, Rate::quaternion_any>(b, dt)
                     : kick<false, Rate::quaternion_any>(b, dt);
      case NormTreatment::project_velocity:
        return fixed ? kick<true, Rate::quaternion_projected>(b, dt)
                     : kick<false, Rate::quaternion_projected>(b, dt);
      default:
        return fixed ? kick<true, Rate::quaternion>(b, dt) : kick<false, Rate::quaternion>(b, dt);
    }
  }

  TimeStepLimit time_step_limit(const RotationBatch& b) const {
    // Rate that sets both the rotation per step and the fixed point's contraction: |ω| times the
    // largest gyroscopic coefficient |I_j − I_k| / I_i (≤ 1 for any physical body), at least 1.
    return rot::fastest_rate_limit(
        b, max_rotation_per_step,
        "rotation (implicit quaternion leapfrog): |omega| dt * gyroscopic factor",
        "|omega| * max(1, |I_j - I_k| / I_i)", [&](std::size_t i) {
          const double w = std::sqrt(b.wx[i] * b.wx[i] + b.wy[i] * b.wy[i] + b.wz[i] * b.wz[i]);
          return w * std::max({1.0, std::abs(b.iy[i] - b.iz[i]) / b.ix[i],
                               std::abs(b.iz[i] - b.ix[i]) / b.iy[i],
                               std::abs(b.ix[i] - b.iy[i]) / b.iz[i]});
        });
  }

 private:
  static void require_dt(double dt, const char* where) {
    if (!(dt > 0.0) || !std::isfinite(dt))
      throw std::invalid_argument(std::string("grains::ImplicitQuaternionLeapfrog::") + where +
                                  ": dt must be positive and finite, got " + message_number(dt));
  }
  void require_state(const RotationBatch& b, const char* where) const {
    if (b.first + b.size > state.size())
      throw std::logic_error(std::string("grains::ImplicitQuaternionLeapfrog::") + where +
                             ": the batch reaches body " + std::to_string(b.first + b.size) +
                             " but the scheme was initialised for " + std::to_string(state.size()) +
                             "; call initialize(batch, dt) after adding bodies");
  }

  /// The scheme's state of the batch's bodies (a batch may be a slice of the scene, from b.first).
  struct RateView {
    double *vx, *vy, *vz, *d0, *d1, *d2, *d3;
  };
  RateView view(const RotationBatch& b) const {
    auto at = [&](const AlignedVector<double>& v) {
      return v.empty() ? nullptr : const_cast<double*>(v.data()) + b.first;
    };
    return {at(state.vx), at(state.vy), at(state.vz), at(state.d0),
            at(state.d1), at(state.d2), at(state.d3)};
  }

  static rot::Vec3 euler_rhs(rot::Vec3 w, rot::Vec3 tb, double ix, double iy, double iz) {
    return {(tb.x + (iy - iz) * w.y * w.z) / ix, (tb.y + (iz - ix) * w.z * w.x) / iy,
            (tb.z + (ix - iy) * w.x * w.y) / iz};
  }

  // What the kick starts from and updates: ν (cayley_drift), or q̇ with a unit q (renormalize),
  // any q (none), or a unit q and the radial part of q̇(n) removed (project_velocity).
  enum class Rate { tangent, quaternion, quaternion_any, quaternion_projected };

  // Steps 1–5 for blocks of Block bodies: every inner loop has a fixed trip count and no exit
  // per body, so it vectorises; the loop over iterations stops per block, when every body of the
  // block meets the stopping test. The first iteration is done in the set-up loop.
  //
  // Stopping test (Hairer & Wanner, Solving ODEs II, 2nd ed., Springer 1996, sect. IV.8, eqs.
  // 8.10–8.12): the fixed point contracts by θ_k = |Δ_k| / |Δ_{k−1}| per iteration, so the error
  // of iterate k is at most θ_k / (1 − θ_k) |Δ_k|; iterate k is accepted when that estimate is
  // ≤ tolerance |ω_1|. Squared and without a square root, with (x + y)² ≤ 2 (x² + y²):
  //     |Δ_k|² (|Δ_k|² + tol² |ω_1|²) ≤ ½ tol² |ω_1|² |Δ_{k−1}|²,
  // a sufficient condition, never met while the iteration does not contract (θ ≥ 1) and met by
  // an exact fixed point (Δ_k = 0); the first iterate (no θ yet) passes only if Δ_1 = 0. It
  // estimates the error itself, where a test on |Δ_k| alone bounds it only after one more
  // iteration. NaN fails every comparison, so it counts as not converged. (|ω_1| stands for
  // |ω_k|: they differ by a relative O(Δt |ω̇| / |ω|), immaterial in a tolerance.)
  template <bool Fixed, Rate R>
  RotationReport kick(const RotationBatch& b, double dt) const {
    constexpr std::size_t Block = 32;
    constexpr bool tangent = R == Rate::tangent;
    const std::size_t n = b.size;
    const std::size_t cap = Fixed ? fixed_iterations : max_iterations;
    const double tol2 = tolerance * tolerance;
    const double half_dt = 0.5 * dt;
    const RateView st = view(b);
    std::size_t count_sum = 0, count_max = 0, bad = 0;
    for (std::size_t s = 0; s < n; s += Block) {
      const std::size_t m = std::min(Block, n - s);
      // The map is ω ← c + e ∘ (ω_y ω_z, ω_z ω_x, ω_x ω_y): c = ω_pred + h τ_b / I and
      // e = h (I_y − I_z, I_z − I_x, I_x − I_y) / I, with h = ½ Δt |q|².
      alignas(64) double cx[Block], cy[Block], cz[Block];
      alignas(64) double ex[Block], ey[Block], ez[Block];
      alignas(64) double wx[Block], wy[Block], wz[Block];  // current iterate
      alignas(64) double r2[Block];                        // |Δ_k|² of the last iteration
      alignas(64) double t2[Block];                        // ½ tol² |ω_1|²
      alignas(64) double done[Block];                      // 1 once the body's own test has passed
      std::int64_t unconverged = 0;
      GRAINS_VECTORIZE_LOOP
      for (std::size_t j = 0; j < m; ++j) {
        const std::size_t i = s + j;
        const rot::Quat q{b.q0[i], b.q1[i], b.q2[i], b.q3[i]};
        const rot::Vec3 t{b.tx[i], b.ty[i], b.tz[i]};
        const rot::Vec3 tb =
            R == Rate::quaternion_any ? rot::rotate_inverse_any(q, t) : rot::rotate_inverse(q, t);
        rot::Vec3 wp;
        double h = half_dt;
        if constexpr (tangent) {
          wp = {st.vx[i], st.vy[i], st.vz[i]};
        } else {
          wp = 2.0 * rot::vec_conj_mul(q, {st.d0[i], st.d1[i], st.d2[i], st.d3[i]});
          h *= rot::dot(q, q);
        }
        const double ix = b.ix[i], iy = b.iy[i], iz = b.iz[i];
        // One division for the three reciprocals (divisions bound this loop); the product of
        // the moments stays far inside double range for any grain (1e-90 for I ~ 1e-30).
        const double r = h / (ix * iy * iz);
        const double rx = iy * iz * r, ry = iz * ix * r, rz = ix * iy * r;
        cx[j] = wp.x + tb.x * rx;
        cy[j] = wp.y + tb.y * ry;
        cz[j] = wp.z + tb.z * rz;
        ex[j] = (iy - iz) * rx;
        ey[j] = (iz - ix) * ry;
        ez[j] = (ix - iy) * rz;
        // Iteration 1, from ω_pred.
        const double nx = cx[j] + ex[j] * wp.y * wp.z;
        const double ny = cy[j] + ey[j] * wp.z * wp.x;
        const double nz = cz[j] + ez[j] * wp.x * wp.y;
        const double dx = nx - wp.x, dy = ny - wp.y, dz = nz - wp.z;
        r2[j] = dx * dx + dy * dy + dz * dz;
        t2[j] = 0.5 * tol2 * (nx * nx + ny * ny + nz * nz);
        done[j] = r2[j] <= 0.0 ? 1.0 : 0.0;  // an exact fixed point
        unconverged += !(r2[j] <= 0.0);
        wx[j] = nx;
        wy[j] = ny;
        wz[j] = nz;
      }
      // Iterations 2..: Step::test records |Δ_k|² and applies the stopping test, Step::record
      // only records it (the iteration before a fixed count's last), Step::plain neither. In
      // tolerance mode a body keeps the iterate at which its own test passed while the others of
      // its block go on, so that its result does not depend on which bodies share its block (the
      // same bits for any slicing of the scene: threads, ranks).
      enum class Step { plain, record, test };
      auto iterate = [&](auto step) {
        constexpr Step S = decltype(step)::value;
        std::int64_t u = 0;
        GRAINS_VECTORIZE_LOOP
        for (std::size_t j = 0; j < m; ++j) {
          const double nx = cx[j] + ex[j] * wy[j] * wz[j];
          const double ny = cy[j] + ey[j] * wz[j] * wx[j];
          const double nz = cz[j] + ez[j] * wx[j] * wy[j];
          if constexpr (S == Step::test) {
            // done: 1 once the body's test has passed, and it keeps its iterate (the flags in
            // doubles, not bools: GCC's vectorised form of bools costs about twice the loop).
            const double keep = done[j];
            const double dx = nx - wx[j], dy = ny - wy[j], dz = nz - wz[j];
            const double c2 = dx * dx + dy * dy + dz * dz;
            const double pass = c2 * (c2 + 2.0 * t2[j]) <= t2[j] * r2[j] ? 1.0 : 0.0;
            const double finished = std::max(keep, pass);
            u += finished == 0.0;
            done[j] = finished;
            r2[j] = c2;  // unread once done
            wx[j] = keep != 0.0 ? wx[j] : nx;
            wy[j] = keep != 0.0 ? wy[j] : ny;
            wz[j] = keep != 0.0 ? wz[j] : nz;
          } else {
            if constexpr (S == Step::record) {
              const double dx = nx - wx[j], dy = ny - wy[j], dz = nz - wz[j];
              r2[j] = dx * dx + dy * dy + dz * dz;
            }
            wx[j] = nx;
            wy[j] = ny;
            wz[j] = nz;
          }
        }
        return u;
      };
      using Plain = std::integral_constant<Step, Step::plain>;
      using Record = std::integral_constant<Step, Step::record>;
      using Test = std::integral_constant<Step, Step::test>;
      std::size_t k = 1;
      if constexpr (Fixed) {
        // The same test as tolerance mode at the same iterate, so a body is reported exactly
        // when tolerance mode would have iterated on.
        for (; k + 2 < cap; ++k) iterate(Plain{});
        if (k + 1 < cap) {
          iterate(Record{});
          ++k;
        }
        if (k < cap) {
          unconverged = iterate(Test{});
          ++k;
        }
      } else {
        for (; k < cap && unconverged != 0; ++k) unconverged = iterate(Test{});
      }
      GRAINS_VECTORIZE_LOOP
      for (std::size_t j = 0; j < m; ++j) {
        const std::size_t i = s + j;
        // The accepted iterate ω_k = ω_pred + h ω̇(ω_{k−1}); Eq. 22 takes that same ω̇, as the
        // paper's loop does (it differs from ω̇(ω_k) by less than the tolerance).
        const rot::Vec3 w{wx[j], wy[j], wz[j]};
        if constexpr (tangent) {
          // ν ← ν + Δt ω̇ = 2 ω_k − ν (h = ½ Δt): so ω(n) = ½ [ν(n−½) + ν(n+½)], Eq. 23, exactly.
          st.vx[i] = 2.0 * w.x - st.vx[i];
          st.vy[i] = 2.0 * w.y - st.vy[i];
          st.vz[i] = 2.0 * w.z - st.vz[i];
        } else {
          // ω̇ = (ω_k − ω_pred) / h: absolute rounding ~ ulp(|ω|) / h, so Δt ω̇ below is
          // rounded like q̇ itself (these treatments exist to be measured, not to be fast).
          const rot::Quat q{b.q0[i], b.q1[i], b.q2[i], b.q3[i]};
          const rot::Quat old{st.d0[i], st.d1[i], st.d2[i], st.d3[i]};
          const rot::Vec3 wp = 2.0 * rot::vec_conj_mul(q, old);
          const double h = half_dt * rot::dot(q, q);
          const rot::Vec3 wd = (1.0 / h) * (w - wp);
          const rot::Quat qdd = 0.5 * rot::mul(q, -0.5 * rot::dot(w, w), wd);
          rot::Quat nw = old + dt * qdd;
          if constexpr (R == Rate::quaternion_projected) {
            const double n2 = rot::dot(q, q);
            const double r = rot::dot(q, 0.5 * (old + nw)) / n2;
            nw = nw - r * q;
          }
          st.d0[i] = nw.w;
          st.d1[i] = nw.x;
          st.d2[i] = nw.y;
          st.d3[i] = nw.z;
        }
        b.wx[i] = w.x;
        b.wy[i] = w.y;
        b.wz[i] = w.z;
      }
      // Every body of a block takes the block's iterations: that is what it costs.
      bad += static_cast<std::size_t>(unconverged);
      count_sum += k * m;
      count_max = std::max(count_max, k);
    }
    RotationReport report;
    report.mean_iterations = n ? static_cast<double>(count_sum) / static_cast<double>(n) : 0.0;
    report.max_iterations = count_max;
    report.not_converged = bad;
    return report;
  }

  // Eq. 24 with the Cayley chord along ν, in the tangent representation (header comment).
  void drift_tangent(const RotationBatch& b, double dt) {
    const std::size_t n = b.size;
    const RateView sv = view(b);
    const double* vx = sv.vx;
    const double* vy = sv.vy;
    const double* vz = sv.vz;
    const double c = 0.25 * dt;
    GRAINS_VECTORIZE_LOOP
    for (std::size_t i = 0; i < n; ++i) {
      // |q(n)| = 1 is the invariant (initialize normalises; this map keeps it to rounding).
      const rot::Quat q{b.q0[i], b.q1[i], b.q2[i], b.q3[i]};
      const rot::Vec3 nu{vx[i], vy[i], vz[i]};
      const rot::Vec3 u = c * nu;
      const double a = rot::dot(u, u);
      rot::Quat qn = (1.0 / (1.0 + a)) * rot::mul(q, 1.0 - a, 2.0 * u);
      // The Cayley map is unit to rounding, but rounding has a bias that would let |q| drift
      // linearly; one Newton step towards |q| = 1 (no square root) removes it.
      qn = (0.5 * (3.0 - rot::dot(qn, qn))) * qn;
      b.q0[i] = qn.w;
      b.q1[i] = qn.x;
      b.q2[i] = qn.y;
      b.q3[i] = qn.z;
      // Step 1 of the next post_force, ω_pred = ν: the estimate the forces see.
      b.wx[i] = nu.x;
      b.wy[i] = nu.y;
      b.wz[i] = nu.z;
    }
  }

  // Eq. 24 as printed, then the reference norm treatments.
  template <NormTreatment Norm>
  void drift(const RotationBatch& b, double dt) {
    const std::size_t n = b.size;
    const RateView sv = view(b);
    double* d0 = sv.d0;
    double* d1 = sv.d1;
    double* d2 = sv.d2;
    double* d3 = sv.d3;
    GRAINS_VECTORIZE_LOOP
    for (std::size_t i = 0; i < n; ++i) {
      const rot::Quat q{b.q0[i], b.q1[i], b.q2[i], b.q3[i]};
      const rot::Quat qd{d0[i], d1[i], d2[i], d3[i]};
      rot::Quat qn = q + dt * qd;
      if constexpr (Norm != NormTreatment::none) qn = (1.0 / std::sqrt(rot::dot(qn, qn))) * qn;
      // Step 1 of the next post_force: the estimate the forces see.
      const rot::Vec3 w = (2.0 / rot::dot(qn, qn)) * rot::vec_conj_mul(qn, qd);
      b.q0[i] = qn.w;
      b.q1[i] = qn.x;
      b.q2[i] = qn.y;
      b.q3[i] = qn.z;
      b.wx[i] = w.x;
      b.wy[i] = w.y;
      b.wz[i] = w.z;
    }
  }
};

}  // namespace grains
