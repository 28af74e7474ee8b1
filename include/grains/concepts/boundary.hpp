#pragma once
// Boundary: planar walls the primary spheres touch with the scene's contact law.
#include <Eigen/Core>
#include <concepts>
#include <ranges>

namespace grains {

/// A plane wall: points p with normal . p >= offset are inside the domain.
struct Plane {
  Eigen::Vector3d normal;  ///< unit normal pointing into the domain
  double offset;           ///< [m]
  double signed_distance(const Eigen::Vector3d& p) const { return normal.dot(p) - offset; }
};

/// A boundary is a fixed set of planes (a sized range of Plane; the simulation copies it once at
/// initialize()). Spheres may touch the planes but must start inside.
template <class B>
concept Boundary = requires(const B& b) {
  requires std::ranges::sized_range<decltype(b.planes())>;
  requires std::convertible_to<std::ranges::range_value_t<decltype(b.planes())>, Plane>;
};

/// A boundary that is an axis-aligned box lower <= x <= upper [m]: the scene's extent along a
/// direction is the box's, not the particles'.
template <class B>
concept BoxBoundary = Boundary<B> && requires(const B& b) {
  { b.upper - b.lower } -> std::convertible_to<Eigen::Vector3d>;
};

}  // namespace grains
