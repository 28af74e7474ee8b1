#pragma once
// Uniform gravity: F = m g on every body, potential energy U = -m g . x.
#include <Eigen/Core>
#include <cmath>
#include <grains/core/exact_sum.hpp>
#include <grains/state/body_arrays.hpp>
#include <stdexcept>
#include <string>

namespace grains {

/// Uniform gravitational field (a Field policy).
struct Gravity {
  Eigen::Vector3d acceleration{0.0, 0.0, -9.81};  ///< g [m/s^2], world frame

  void validate() const {
    if (!acceleration.allFinite())
      throw std::invalid_argument("grains::Gravity: acceleration must be finite");
  }
  /// Its parameters (compared on load) and state, for checkpoints (grains/io/checkpoint.hpp).
  template <class Archive>
  void checkpoint(Archive& a) const {
    a.param("acceleration", acceleration);
  }

  void add_forces(BodyArrays& b) const { add_forces(b, 0, b.size()); }
  /// The force on bodies [first, last) alone (each thread of a step adds it to its own share).
  void add_forces(BodyArrays& b, std::size_t first, std::size_t last) const {
    const double gx = acceleration.x(), gy = acceleration.y(), gz = acceleration.z();
    const double* m = b.mass.data();
    double *fx = b.fx.data(), *fy = b.fy.data(), *fz = b.fz.data();
    for (std::size_t i = first; i < last; ++i) {
      fx[i] += m[i] * gx;
      fy[i] += m[i] * gy;
      fz[i] += m[i] * gz;
    }
  }

  /// -m g . x of bodies [first, last), one term per body, into `sum` [J] (ExactFieldEnergy).
  void add_potential_energy(const BodyArrays& b, ExactSum& sum, std::size_t first,
                            std::size_t last) const {
    for (std::size_t i = first; i < last; ++i)
      sum.add(-(b.mass[i] * (acceleration.x() * b.x[i] + acceleration.y() * b.y[i] +
                             acceleration.z() * b.z[i])));
  }
  /// The exact sum over all bodies, rounded once [J].
  double potential_energy(const BodyArrays& b) const {
    ExactSum u;
    add_potential_energy(b, u, 0, b.size());
    return u.value();
  }
};

}  // namespace grains
