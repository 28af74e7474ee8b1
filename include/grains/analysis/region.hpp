#pragma once
// Axis-aligned box: the container, the virtual measuring box of φ and z, the bulk region of g(r).
#include <Eigen/Core>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace grains::analysis {

/// Closed axis-aligned box [lo.x, hi.x] x [lo.y, hi.y] x [lo.z, hi.z] in world coordinates.
struct AxisBox {
  Eigen::Vector3d lo = Eigen::Vector3d::Zero();  ///< lower corner [m]
  Eigen::Vector3d hi = Eigen::Vector3d::Zero();  ///< upper corner [m]

  bool contains(double x, double y, double z) const noexcept {
    return x >= lo.x() && x <= hi.x() && y >= lo.y() && y <= hi.y() && z >= lo.z() && z <= hi.z();
  }
  double volume() const noexcept { return (hi - lo).prod(); }  ///< [m^3]
  /// Each face moved `inset` [m] inwards (negative: outwards).
  AxisBox shrunk(double inset) const { return {lo.array() + inset, hi.array() - inset}; }

  /// Throws std::invalid_argument unless every coordinate is finite and lo < hi on each axis;
  /// `what` names the box in the message.
  void validate(const std::string& what) const {
    for (int k = 0; k < 3; ++k)
      if (!(std::isfinite(lo[k]) && std::isfinite(hi[k]) && lo[k] < hi[k])) {
        std::ostringstream m;
        m.precision(17);
        m << what << ": axis "
          << "xyz"[k] << " spans [" << lo[k] << ", " << hi[k]
          << "] m; a box needs finite bounds with lo < hi on every axis (an inset too large "
             "for the container also empties it)";
        throw std::invalid_argument(m.str());
      }
  }
};

}  // namespace grains::analysis
