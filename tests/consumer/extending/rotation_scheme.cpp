// docs/extending.md, "A rotation scheme": the explicit midpoint rule (second order), written with
// the grains::rot helpers, checked on the free symmetric top.
#include <cmath>
#include <cstddef>
#include <grains/concepts/rotation_integrator.hpp>
#include <grains/drivers/rigid_body_run.hpp>
#include <grains/rotation/batch_common.hpp>
#include <grains/rotation/quaternion_math.hpp>
#include <string_view>

#include "check.hpp"

struct ExplicitMidpoint {
  static constexpr std::string_view name = "midpoint";
  static constexpr bool accepts_slices = true;  // no per-body state: slices may run on threads
  double max_rotation_per_step = 0.1;           ///< largest |omega| dt accepted [rad]

  void validate() const {
    grains::rot::require_rotation_bound(max_rotation_per_step, "ExplicitMidpoint");
  }
  void initialize(const grains::RotationBatch& b, double dt) {
    validate();
    grains::rot::start_unit_batch(b, dt, "ExplicitMidpoint");
  }
  /// The whole step with the torque at t: q to t + dt, omega to t + dt (the forces see both).
  void pre_force(const grains::RotationBatch& b, double dt) const {
    using namespace grains::rot;
    for (std::size_t i = 0; i < b.size; ++i) {
      const Vec3 tau{b.tx[i], b.ty[i], b.tz[i]};
      const double ix = b.ix[i], iy = b.iy[i], iz = b.iz[i];
      auto rate = [&](Quat q, Vec3 w) {  // Euler's equations in the body frame
        const Vec3 t = rotate_inverse(q, tau);
        return Vec3{(t.x + (iy - iz) * w.y * w.z) / ix, (t.y + (iz - ix) * w.z * w.x) / iy,
                    (t.z + (ix - iy) * w.x * w.y) / iz};
      };
      const Quat q{b.q0[i], b.q1[i], b.q2[i], b.q3[i]};
      const Vec3 w{b.wx[i], b.wy[i], b.wz[i]};
      const Vec3 wm = w + (0.5 * dt) * rate(q, w);
      Quat qm = q + (0.25 * dt) * mul(q, 0.0, w);  // q at the midpoint: q' = q (0, w) / 2
      qm = (1.0 / std::sqrt(dot(qm, qm))) * qm;
      Quat qn = q + (0.5 * dt) * mul(qm, 0.0, wm);
      qn = (1.0 / std::sqrt(dot(qn, qn))) * qn;
      const Vec3 wn = w + dt * rate(qm, wm);
      b.q0[i] = qn.w, b.q1[i] = qn.x, b.q2[i] = qn.y, b.q3[i] = qn.z;
      b.wx[i] = wn.x, b.wy[i] = wn.y, b.wz[i] = wn.z;
    }
  }
  grains::RotationReport post_force(const grains::RotationBatch&, double) const { return {}; }
  grains::TimeStepLimit time_step_limit(const grains::RotationBatch& b) const {
    return grains::rot::fastest_rate_limit(
        b, max_rotation_per_step, "rotation (explicit midpoint): |omega| dt", "|omega|",
        [&](std::size_t i) {
          return std::sqrt(b.wx[i] * b.wx[i] + b.wy[i] * b.wy[i] + b.wz[i] * b.wz[i]);
        });
  }
};
static_assert(grains::RotationIntegrator<ExplicitMidpoint>);

int main() {
  // A free symmetric top, I = (1, 1, 2) kg m^2, omega = (A, 0, W): omega_z stays W and (omega_x,
  // omega_y) turns at Omega = (I3 - I1) / I1 W = W, omega_x = A cos(W t), omega_y = A sin(W t).
  const double A = 0.3, W = 1.0, dt = 1e-3;
  grains::RigidBodyRun<ExplicitMidpoint> top(ExplicitMidpoint{}, dt);
  top.add_body({1.0, 1.0, 2.0}, {A, 0.0, W});
  top.run(10000);
  const double t = top.time();
  check_close("omega_x(10 s) [rad/s]", top.omega_body(0).x(), A * std::cos(W * t), 1e-5);
  check_close("omega_y(10 s) [rad/s]", top.omega_body(0).y(), A * std::sin(W * t), 1e-5);
  check_close("omega_z(10 s) [rad/s]", top.omega_body(0).z(), W, 1e-9);
  return failures ? 1 : 0;
}
