#pragma once
// RotationIntegrator: advances orientations and body-frame angular velocities of a batch of bodies.
#include <Eigen/Core>
#include <concepts>
#include <cstddef>
#include <grains/core/time_step_limit.hpp>
#include <grains/state/body_arrays.hpp>
#include <string_view>
#include <type_traits>

namespace grains {

/// The rotational state of a batch of bodies, as unit-stride arrays (structure of arrays).
struct RotationBatch {
  std::size_t size = 0;
  double* q0 = nullptr;  ///< orientation body -> world, scalar part
  double* q1 = nullptr;
  double* q2 = nullptr;
  double* q3 = nullptr;
  double* wx = nullptr;  ///< angular velocity [rad/s], body frame
  double* wy = nullptr;
  double* wz = nullptr;
  const double* tx = nullptr;  ///< torque [N m], world frame
  const double* ty = nullptr;
  const double* tz = nullptr;
  const double* ix = nullptr;  ///< principal moments [kg m^2]
  const double* iy = nullptr;
  const double* iz = nullptr;
  /// Where the batch starts among the bodies the scheme was initialised with: a scheme that keeps
  /// its own per-body state reads it at first + i. A scheme that says
  /// `static constexpr bool accepts_slices = true;` gets pre_force and post_force on slices of
  /// rotation_slice bodies, several at once on threads (initialize gets the whole scene); any
  /// other scheme gets the whole scene in one call, on one thread.
  std::size_t first = 0;
};

/// Bodies per slice of a rotation batch: slices start at multiples of it, whatever the thread
/// count, so a scheme that works in blocks (of a size dividing it) groups bodies the same way on
/// any number of threads.
inline constexpr std::size_t rotation_slice = 64;

/// What an iterating scheme tells about its last post_force call (zeros for explicit schemes).
struct RotationReport {
  double mean_iterations = 0.0;    ///< fixed-point iterations per body, averaged over the batch
  std::size_t max_iterations = 0;  ///< largest count any body needed
  std::size_t not_converged = 0;   ///< bodies that hit the iteration cap without converging
};

/// Kick-drift-kick contract, shared with the translation integrator:
///  - initialize(b, dt): once, with q, omega and the torque synchronous at t0;
///  - pre_force(b, dt): advance q from t to t+dt (and omega to whatever the forces should see);
///  - post_force(b, dt): with the torque at t+dt, make omega synchronous with q at t+dt.
/// time_step_limit(b) bounds dt by the fastest rotation (|omega| dt) the scheme tolerates.
template <class R>
concept RotationIntegrator = std::is_default_constructible_v<R> &&
    requires(R& r, const R& cr, const RotationBatch& b, double dt) {
  { R::name } -> std::convertible_to<std::string_view>;
  { r.initialize(b, dt) } -> std::same_as<void>;
  { r.pre_force(b, dt) } -> std::same_as<void>;
  { r.post_force(b, dt) } -> std::same_as<RotationReport>;
  { cr.time_step_limit(b) } -> std::same_as<TimeStepLimit>;
};

/// A scheme that takes slices of rotation_slice bodies (`static constexpr bool accepts_slices =
/// true;`): each thread turns its own share of the bodies; any other scheme turns the whole scene
/// in one call on one thread.
template <class R>
concept SlicedRotation = RotationIntegrator<R> && requires {
  R::accepts_slices;
} && bool(R::accepts_slices);

/// A scheme whose angular velocities take an impulse after its post_force (the stiff damping's,
/// passes/stiff_damping.hpp): half_step_omega(b, i) is body i's body-frame angular velocity the
/// next drift turns with [rad/s], add_angular_velocity(b, i, dwx, dwy, dwz) adds a body-frame
/// change to it [rad/s].
template <class R>
concept ImpulseAcceptingRotation = RotationIntegrator<R> &&
    requires(R& r, BodyArrays& b, std::size_t i, double dw) {
  { r.half_step_omega(b, i) } -> std::convertible_to<Eigen::Vector3d>;
  r.add_angular_velocity(b, i, dw, dw, dw);
};

}  // namespace grains
