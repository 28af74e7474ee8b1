#pragma once
// Plane walls: grains::BoxWalls (the six faces of an axis-aligned box) and grains::PlaneWalls (any
// set of planes). Spheres touch them with the scene's contact law and material, with R* = R and
// m* = the body's mass (a wall is rigid and fixed).
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <grains/concepts/boundary.hpp>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace grains {

/// The six walls of the box lower <= x <= upper (a Boundary policy).
struct BoxWalls {
  Eigen::Vector3d lower = Eigen::Vector3d::Zero();  ///< corner with the smallest coordinates [m]
  Eigen::Vector3d upper = Eigen::Vector3d::Zero();  ///< corner with the largest coordinates [m]

  void validate() const {
    if (!lower.allFinite() || !upper.allFinite() || !((upper - lower).minCoeff() > 0.0))
      throw std::invalid_argument(
          "grains::BoxWalls: upper must exceed lower in x, y and z (finite "
          "corners [m])");
  }
  /// Its parameters (compared on load) and state, for checkpoints (grains/io/checkpoint.hpp).
  template <class Archive>
  void checkpoint(Archive& a) const {
    a.param("lower", lower);
    a.param("upper", upper);
  }
  /// Order: -x, +x, -y, +y, -z (floor), +z (ceiling) faces; normals point into the box.
  std::array<Plane, 6> planes() const {
    return {Plane{{1, 0, 0}, lower.x()}, Plane{{-1, 0, 0}, -upper.x()},
            Plane{{0, 1, 0}, lower.y()}, Plane{{0, -1, 0}, -upper.y()},
            Plane{{0, 0, 1}, lower.z()}, Plane{{0, 0, -1}, -upper.z()}};
  }
};

/// Any set of plane walls (a Boundary policy); validate() requires unit normals.
struct PlaneWalls {
  std::vector<Plane> walls;  ///< each: unit normal into the domain, offset [m]

  void validate() const {
    for (std::size_t k = 0; k < walls.size(); ++k) {
      const double len = walls[k].normal.norm();
      if (!walls[k].normal.allFinite() || !std::isfinite(walls[k].offset) ||
          !(std::abs(len - 1.0) <= 1e-12))
        throw std::invalid_argument("grains::PlaneWalls: wall " + std::to_string(k) +
                                    " needs a finite unit normal and a finite offset [m]");
    }
  }
  std::span<const Plane> planes() const { return walls; }
  /// Its parameters (compared on load) and state, for checkpoints (grains/io/checkpoint.hpp).
  template <class Archive>
  void checkpoint(Archive& a) const {
    a.param("walls", walls.size());
    for (const Plane& w : walls) {
      a.param("normal", w.normal);
      a.param("offset", w.offset);
    }
  }
};

static_assert(Boundary<BoxWalls> && Boundary<PlaneWalls>);

}  // namespace grains
