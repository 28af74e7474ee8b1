#pragma once
// grains::RigidBodyRun<Scheme>: free or dipole-torqued rigid bodies integrated by one rotation
// scheme alone, with the same kick–drift–kick calls the Simulation makes. It backs the
// rotation_trajectory tool, the rotation tests and the speed-against-error benchmark.
//
// Torque model: a body-fixed magnetic dipole μ_b in a uniform field B,
//   τ_world = (R(q) μ_b) × B  [N m],   U = −(R(q) μ_b) · B  [J],
// a conservative, orientation-dependent torque (a spherical pendulum in SO(3)); μ_b = 0 gives the
// free body. Energy = ½ ω_b · I ω_b + U.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>

#include <grains/concepts/rotation_integrator.hpp>
#include <grains/core/aligned_vector.hpp>
#include <grains/core/time_step_limit.hpp>

namespace grains {

/// A body-fixed dipole in a uniform field; the zero dipole means torque-free.
struct DipoleInField {
  Eigen::Vector3d moment_body = Eigen::Vector3d::Zero();  ///< μ_b [A m^2], body frame
  Eigen::Vector3d field = Eigen::Vector3d::Zero();        ///< B [T], world frame
  bool active() const { return moment_body.squaredNorm() > 0.0 && field.squaredNorm() > 0.0; }
};

template <RotationIntegrator Scheme>
class RigidBodyRun {
 public:
  explicit RigidBodyRun(Scheme scheme = {}, double dt = 0.0, DipoleInField dipole = {})
      : scheme_(std::move(scheme)), dt_(dt), dipole_(std::move(dipole)) {
    if (!(dt_ > 0.0) || !std::isfinite(dt_))
      throw std::invalid_argument("grains::RigidBodyRun: dt must be positive and finite, got " +
                                  message_number(dt_));
  }

  /// Adds a body: principal moments [kg m^2], body-frame ω [rad/s], orientation body -> world
  /// (normalised here). Returns its index.
  std::size_t add_body(const Eigen::Vector3d& inertia, const Eigen::Vector3d& omega_body,
                       const Eigen::Quaterniond& orientation = Eigen::Quaterniond::Identity()) {
    if (initialized_)
      throw std::logic_error("grains::RigidBodyRun::add_body: add bodies before initialize()");
    if (!(inertia.minCoeff() > 0.0) || !inertia.allFinite())
      throw std::invalid_argument("grains::RigidBodyRun::add_body: principal moments must be "
                                  "positive and finite");
    if (!orientation.coeffs().allFinite() || orientation.norm() == 0.0)
      throw std::invalid_argument("grains::RigidBodyRun::add_body: orientation must be a "
                                  "non-zero finite quaternion");
    if (!omega_body.allFinite())
      throw std::invalid_argument("grains::RigidBodyRun::add_body: omega must be finite");
    const Eigen::Quaterniond q = orientation.normalized();
    q0_.push_back(q.w()); q1_.push_back(q.x()); q2_.push_back(q.y()); q3_.push_back(q.z());
    wx_.push_back(omega_body.x()); wy_.push_back(omega_body.y()); wz_.push_back(omega_body.z());
    ix_.push_back(inertia.x()); iy_.push_back(inertia.y()); iz_.push_back(inertia.z());
    tx_.push_back(0.0); ty_.push_back(0.0); tz_.push_back(0.0);
    return q0_.size() - 1;
  }

  /// Torques at t0, then the scheme's initialize; throws UnsafeTimeStep if dt exceeds its limit.
  void initialize() {
    if (initialized_) return;
    const TimeStepLimit limit = scheme_.time_step_limit(batch());
    if (dt_ > limit.max_dt) throw UnsafeTimeStep(dt_, limit);
    compute_torques();
    scheme_.initialize(batch(), dt_);
    initialized_ = true;
  }

  void step() {
    if (!initialized_) initialize();
    scheme_.pre_force(batch(), dt_);
    compute_torques();
    report_ = scheme_.post_force(batch(), dt_);
    ++steps_;
  }

  void run(std::size_t steps) {
    for (std::size_t n = 0; n < steps; ++n) step();
  }

  std::size_t size() const noexcept { return q0_.size(); }
  double time() const noexcept { return static_cast<double>(steps_) * dt_; }  ///< [s]
  double time_step() const noexcept { return dt_; }                           ///< [s]
  std::size_t step_count() const noexcept { return steps_; }
  const RotationReport& last_report() const noexcept { return report_; }
  Scheme& scheme() noexcept { return scheme_; }
  const DipoleInField& dipole() const noexcept { return dipole_; }

  Eigen::Quaterniond orientation(std::size_t i) const { return {q0_[i], q1_[i], q2_[i], q3_[i]}; }
  Eigen::Vector3d omega_body(std::size_t i) const { return {wx_[i], wy_[i], wz_[i]}; }
  Eigen::Vector3d inertia(std::size_t i) const { return {ix_[i], iy_[i], iz_[i]}; }
  Eigen::Vector3d omega_world(std::size_t i) const {
    return orientation(i).normalized() * omega_body(i);
  }
  /// L = R(q) I ω_b [kg m^2/s], world frame.
  Eigen::Vector3d angular_momentum_world(std::size_t i) const {
    return orientation(i).normalized() * inertia(i).cwiseProduct(omega_body(i));
  }
  double kinetic_energy(std::size_t i) const {  ///< [J]
    return 0.5 * omega_body(i).dot(inertia(i).cwiseProduct(omega_body(i)));
  }
  double potential_energy(std::size_t i) const {  ///< [J]
    if (!dipole_.active()) return 0.0;
    return -(orientation(i).normalized() * dipole_.moment_body).dot(dipole_.field);
  }
  double energy(std::size_t i) const { return kinetic_energy(i) + potential_energy(i); }  ///< [J]

  RotationBatch batch() {
    return RotationBatch{q0_.size(), q0_.data(), q1_.data(), q2_.data(), q3_.data(),
                         wx_.data(), wy_.data(), wz_.data(), tx_.data(), ty_.data(),
                         tz_.data(), ix_.data(), iy_.data(), iz_.data()};
  }

 private:
  void compute_torques() {
    if (!dipole_.active()) return;
    for (std::size_t i = 0; i < q0_.size(); ++i) {
      const Eigen::Vector3d mu = orientation(i).normalized() * dipole_.moment_body;
      const Eigen::Vector3d t = mu.cross(dipole_.field);
      tx_[i] = t.x(); ty_[i] = t.y(); tz_[i] = t.z();
    }
  }

  Scheme scheme_;
  double dt_;
  DipoleInField dipole_;
  AlignedVector<double> q0_, q1_, q2_, q3_, wx_, wy_, wz_, tx_, ty_, tz_, ix_, iy_, iz_;
  RotationReport report_;
  std::size_t steps_ = 0;
  bool initialized_ = false;
};

}  // namespace grains
