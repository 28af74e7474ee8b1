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
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <grains/concepts/rotation_integrator.hpp>
#include <grains/core/aligned_vector.hpp>
#include <grains/core/time_step_limit.hpp>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace grains {

/// A body-fixed dipole in a uniform field; the zero dipole means torque-free.
struct DipoleInField {
  Eigen::Vector3d moment_body = Eigen::Vector3d::Zero();  ///< μ_b [A m^2], body frame
  Eigen::Vector3d field = Eigen::Vector3d::Zero();        ///< B [T], world frame
  bool active() const { return moment_body.squaredNorm() > 0.0 && field.squaredNorm() > 0.0; }
};

/// A body whose inputs leave what double precision resolves: its step limit would underflow (0
/// or subnormal) or overflow, or its kinetic energy or |omega|^2 would. Names the input at fault
/// (input()), its value and its range; detail() is the message without the class's name.
class BodyBeyondDouble : public std::invalid_argument {
 public:
  enum class Input { omega, inertia };
  BodyBeyondDouble(Input input, const std::string& detail)
      : std::invalid_argument("grains::RigidBodyRun: " + detail), input_(input), detail_(detail) {}
  Input input() const noexcept { return input_; }
  const std::string& detail() const noexcept { return detail_; }

 private:
  Input input_;
  std::string detail_;
};

/// The largest ratio of a body's principal moments RigidBodyRun takes: the schemes' rates per
/// rad/s of omega grow with the ratio (at most max(1, I_max / I_min)), and at this one a step
/// limit of order 1e-300 s x the rotation bound still is a normal double.
inline constexpr double max_inertia_ratio = 1e300;
/// The largest |omega| [rad/s] RigidBodyRun takes, whatever the moments: its squared components
/// (every scheme's rate and energy) stay finite.
inline constexpr double max_omega_norm = 1e150;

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
      throw std::invalid_argument(
          "grains::RigidBodyRun::add_body: principal moments must be "
          "positive and finite");
    if (!orientation.coeffs().allFinite() || orientation.norm() == 0.0)
      throw std::invalid_argument(
          "grains::RigidBodyRun::add_body: orientation must be a "
          "non-zero finite quaternion");
    if (!omega_body.allFinite())
      throw std::invalid_argument("grains::RigidBodyRun::add_body: omega must be finite");
    const Eigen::Quaterniond q = orientation.normalized();
    q0_.push_back(q.w());
    q1_.push_back(q.x());
    q2_.push_back(q.y());
    q3_.push_back(q.z());
    wx_.push_back(omega_body.x());
    wy_.push_back(omega_body.y());
    wz_.push_back(omega_body.z());
    ix_.push_back(inertia.x());
    iy_.push_back(inertia.y());
    iz_.push_back(inertia.z());
    tx_.push_back(0.0);
    ty_.push_back(0.0);
    tz_.push_back(0.0);
    return q0_.size() - 1;
  }

  /// Torques at t0, then the scheme's initialize. Throws BodyBeyondDouble (naming omega or the
  /// moments, with their range) when a body's step limit or energy leaves double range, and
  /// UnsafeTimeStep if dt exceeds the limit (which is then a step a double can hold).
  void initialize() {
    if (initialized_) return;
    for (std::size_t i = 0; i < size(); ++i) require_resolvable_body(i);
    const TimeStepLimit limit = scheme_.time_step_limit(batch());
    if (!(limit.max_dt >=
          std::numeric_limits<double>::min()))  // (not reached after the checks above)
      throw BodyBeyondDouble(BodyBeyondDouble::Input::omega,
                             "the largest safe step, set by " + limit.term + " (" + limit.detail +
                                 "), is " + message_number(limit.max_dt) +
                                 " s: no double-precision step resolves it");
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
      tx_[i] = t.x();
      ty_[i] = t.y();
      tz_[i] = t.z();
    }
  }

  /// Body i's inputs within double range: the moments' ratio at most max_inertia_ratio, then
  /// |omega| at most the smallest of max_omega_norm, sqrt(max double / I_max) / 2 (the kinetic
  /// energy <= max double / 8) and the speed at which the scheme's step limit (homogeneous of
  /// degree -1 in |omega|: limit(omega) = limit(omega / |omega|) / |omega|) reaches the smallest
  /// normal double.
  void require_resolvable_body(std::size_t i) {
    const Eigen::Vector3d I = inertia(i), w = omega_body(i);
    auto list = [](const Eigen::Vector3d& v) {
      return message_number(v.x()) + ", " + message_number(v.y()) + ", " + message_number(v.z());
    };
    const std::string body = size() > 1 ? "body " + std::to_string(i) + ": " : "";
    const double ratio = I.maxCoeff() / I.minCoeff();
    if (!(ratio <= max_inertia_ratio))
      throw BodyBeyondDouble(BodyBeyondDouble::Input::inertia,
                             body + "the principal moments " + list(I) +
                                 " kg m^2 differ by a factor of " + message_number(ratio) +
                                 " (largest / smallest); the rotation's step limit is not a "
                                 "double-precision number beyond " +
                                 message_number(max_inertia_ratio) +
                                 ": give moments within that factor of each other");
    const double norm = std::hypot(w.x(), w.y(), w.z());
    if (norm == 0.0) return;
    // The scheme's limit at the same direction and |omega| = 1 rad/s (this body alone).
    double q[4] = {q0_[i], q1_[i], q2_[i], q3_[i]},
           u[3] = {w.x() / norm, w.y() / norm, w.z() / norm};
    const double zero[3] = {0.0, 0.0, 0.0}, m[3] = {I.x(), I.y(), I.z()};
    const double unit_limit =
        scheme_
            .time_step_limit(RotationBatch{1, &q[0], &q[1], &q[2], &q[3], &u[0], &u[1], &u[2],
                                           &zero[0], &zero[1], &zero[2], &m[0], &m[1], &m[2]})
            .max_dt;
    const double w_max = std::min(
        {max_omega_norm, 0.5 * std::sqrt(std::numeric_limits<double>::max() / I.maxCoeff()),
         unit_limit / std::numeric_limits<double>::min()});
    if (!(norm <= w_max))
      throw BodyBeyondDouble(
          BodyBeyondDouble::Input::omega,
          body + "|omega| = " + message_number(norm) + " rad/s (omega = " + list(w) +
              ") puts the rotation's step limit or kinetic energy beyond double precision for "
              "the moments " +
              list(I) + " kg m^2: give |omega| <= " + message_number(w_max) + " rad/s");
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
