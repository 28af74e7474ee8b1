#pragma once
// ParticleShape: what Simulation needs to know of one rigid particle type (Sphere, Clump<N>).
#include <Eigen/Core>
#include <concepts>
#include <cstddef>
#include <grains/particle/primary_sphere.hpp>

namespace grains {

/// A rigid particle made of `sphere_count` primary spheres fixed in a body frame whose origin is
/// the centre of mass and whose axes are the principal axes. `isotropic` is a compile-time promise
/// that every instance has three equal principal moments (then Euler's equations decouple and
/// Simulation integrates rotation without the gyroscopic term).
template <class P>
concept ParticleShape = requires(const P& p) {
  { P::sphere_count } -> std::convertible_to<std::size_t>;
  { P::isotropic } -> std::convertible_to<bool>;
  { p.mass() } -> std::convertible_to<double>;                        // [kg]
  { p.principal_moments() } -> std::convertible_to<Eigen::Vector3d>;  // [kg m^2]
  { p.body_spheres()[0] } -> std::convertible_to<PrimarySphere>;      // body frame [m]
  { p.bounding_radius() } -> std::convertible_to<double>;             // [m]
}
&&(P::sphere_count >= 1);

/// A shape that knows the volume of its union of spheres [m^3] (the density of the Rayleigh
/// time); without it the sum of the sphere volumes bounds the union from above.
template <class P>
concept ShapeWithVolume = ParticleShape<P> && requires(const P& p) {
  { p.volume() } -> std::convertible_to<double>;
};

}  // namespace grains
