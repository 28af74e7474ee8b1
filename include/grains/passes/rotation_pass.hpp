#pragma once
// grains::detail::RotationPass: the rotation half of a step — the scheme's pre_force and
// post_force on slices of rotation_slice bodies (a scheme that accepts_slices; otherwise the whole
// scene in one call), the world angular velocity after each post_force, and the slices' reports
// combined in slice order (the same for any thread count). grains::Simulation owns one when its
// bodies turn through a RotationIntegrator and calls it on each thread's share of the bodies
// (a share starts and ends on slice boundaries).
#include <algorithm>
#include <cstddef>
#include <grains/concepts/rotation_integrator.hpp>
#include <grains/core/vectorize.hpp>
#include <grains/rotation/quaternion_math.hpp>
#include <grains/state/body_arrays.hpp>
#include <vector>

namespace grains::detail {

/// The bodies as one rotation batch (the scheme writes q and omega through it).
inline RotationBatch rotation_batch(const BodyArrays& bodies) {
  auto& b = const_cast<BodyArrays&>(bodies);
  return RotationBatch{b.size(),    b.q0.data(), b.q1.data(), b.q2.data(), b.q3.data(),
                       b.wx.data(), b.wy.data(), b.wz.data(), b.tx.data(), b.ty.data(),
                       b.tz.data(), b.ix.data(), b.iy.data(), b.iz.data()};
}
/// Bodies [first, first + count) (clipped to the scene) as a rotation batch.
inline RotationBatch rotation_batch(const BodyArrays& bodies, std::size_t first,
                                    std::size_t count) {
  RotationBatch b = rotation_batch(bodies);
  const std::size_t k = std::min(first, b.size);
  count = std::min(count, b.size - k);
  for (double** p : {&b.q0, &b.q1, &b.q2, &b.q3, &b.wx, &b.wy, &b.wz}) *p += k;
  for (const double** p : {&b.tx, &b.ty, &b.tz, &b.ix, &b.iy, &b.iz}) *p += k;
  b.size = count;
  b.first = k;
  return b;
}

/// World-frame omega = R(q) omega_body for bodies [first, last) (the contacts read it).
inline void update_world_omega(BodyArrays& B, std::size_t first, std::size_t last) {
  const double *q0 = B.q0.data(), *q1 = B.q1.data(), *q2 = B.q2.data(), *q3 = B.q3.data();
  const double *wx = B.wx.data(), *wy = B.wy.data(), *wz = B.wz.data();
  double *ox = B.owx.data(), *oy = B.owy.data(), *oz = B.owz.data();
  GRAINS_VECTORIZE_LOOP
  for (std::size_t i = first; i < last; ++i) {
    const rot::Vec3 w = rot::rotate({q0[i], q1[i], q2[i], q3[i]}, {wx[i], wy[i], wz[i]});
    ox[i] = w.x;
    oy[i] = w.y;
    oz[i] = w.z;
  }
}

template <class Scheme>
class RotationPass {
 public:
  /// Slices of a scene of n bodies: rotation_slice bodies each for a scheme that accepts slices,
  /// otherwise one (none for no bodies).
  static std::size_t slices(std::size_t n) {
    if constexpr (SlicedRotation<Scheme>) return (n + rotation_slice - 1) / rotation_slice;
    return n == 0 ? 0 : 1;
  }
  static std::size_t slice_size(std::size_t n) { return slices(n) > 1 ? rotation_slice : n; }

  /// At initialize() and after a load: one report per slice.
  void start(std::size_t n) { reports_.resize(slices(n)); }

  /// The scheme's pre_force (pre) or post_force and the world omega (!pre) for bodies
  /// [first, last): its slices there, or the whole scene for a scheme that does not take slices
  /// (then [first, last) is every body).
  void turn(Scheme& scheme, bool pre, std::size_t first, std::size_t last, BodyArrays& B,
            double dt) {
    const std::size_t size = slice_size(B.size());
    if (size == 0) return;  // no bodies
    for (std::size_t k = first / size; k * size < last; ++k) {
      if (pre) {
        scheme.pre_force(rotation_batch(B, k * size, size), dt);
      } else {
        reports_[k] = scheme.post_force(rotation_batch(B, k * size, size), dt);
        update_world_omega(B, k * size, std::min(last, (k + 1) * size));
      }
    }
  }

  /// The slices' reports of the last post_force, combined in slice order, for n bodies.
  RotationReport report(std::size_t n) const {
    const std::size_t size = slice_size(n);
    RotationReport r;
    double iterations = 0.0;
    for (std::size_t k = 0; k < reports_.size(); ++k) {
      const RotationReport& s = reports_[k];
      iterations += s.mean_iterations * static_cast<double>(std::min(size, n - k * size));
      r.max_iterations = std::max(r.max_iterations, s.max_iterations);
      r.not_converged += s.not_converged;
    }
    r.mean_iterations = n ? iterations / static_cast<double>(n) : 0.0;
    return r;
  }

 private:
  std::vector<RotationReport> reports_;  ///< per slice of the last post_force
};

}  // namespace grains::detail
