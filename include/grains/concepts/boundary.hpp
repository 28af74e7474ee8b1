#pragma once
// Boundary: planar walls the primary spheres touch with the scene's contact law.
#include <Eigen/Core>
#include <concepts>
#include <iterator>

namespace grains {

/// A plane wall: points p with normal . p >= offset are inside the domain.
struct Plane {
  Eigen::Vector3d normal;  ///< unit normal pointing into the domain
  double offset;           ///< [m]
  double signed_distance(const Eigen::Vector3d& p) const { return normal.dot(p) - offset; }
};

namespace detail {
/// std::ranges::sized_range<R> with a range_value_t convertible to Plane, spelled with what
/// <iterator> declares (the range access objects, iter_value_t) so that a scene need not parse
/// <ranges>.
template <class R>
concept SizedPlaneRange = requires(R& r) {
  std::ranges::begin(r);
  std::ranges::end(r);
  std::ranges::size(r);
  requires std::convertible_to<std::iter_value_t<decltype(std::ranges::begin(r))>, Plane>;
};
}  // namespace detail

/// A boundary is a fixed set of planes (a sized range of Plane; the simulation copies it once at
/// initialize()). Spheres may touch the planes but must start inside.
template <class B>
concept Boundary = requires(const B& b) {
  requires detail::SizedPlaneRange<decltype(b.planes())>;
};

/// A boundary that is an axis-aligned box lower <= x <= upper [m]: the scene's extent along a
/// direction is the box's, not the particles'.
template <class B>
concept BoxBoundary = Boundary<B> && requires(const B& b) {
  { b.upper - b.lower } -> std::convertible_to<Eigen::Vector3d>;
};

}  // namespace grains
