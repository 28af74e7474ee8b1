#pragma once
// What Simulation::add_particle and initialize() check of the particles they are given, and how a
// particle is stored: its body (state/body_arrays.hpp), its primary spheres in the body frame and
// the scene's extent (engine/time_step_guard.hpp). Bad input gets one error naming the particle
// and what is wrong.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/concepts/particle_shape.hpp>
#include <grains/engine/time_step_guard.hpp>
#include <grains/state/body_arrays.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace grains::detail {

[[noreturn, gnu::cold]] inline void refuse_particle(std::size_t b, const std::string& what) {
  throw std::invalid_argument("grains::Simulation::add_particle: particle " + std::to_string(b) +
                              " has " + what);
}
/// Every coordinate finite (the checks below read coordinates rather than Eigen's reductions:
/// they only decide, and a scene compiles fewer expressions).
inline bool finite(const Eigen::Vector3d& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}
inline void require_finite(const Eigen::Vector3d& v, const char* what, std::size_t b) {
  if (!finite(v)) refuse_particle(b, std::string("a non-finite ") + what);
}

/// Refuses particle b unless its state is finite, its orientation a non-zero quaternion, and its
/// mass, principal moments and primary spheres positive and finite.
template <class Particle>
void check_particle(const Particle& shape, std::size_t b, const Eigen::Vector3d& position,
                    const Eigen::Quaterniond& orientation, const Eigen::Vector3d& velocity,
                    const Eigen::Vector3d& omega_world) {
  require_finite(position, "position", b);
  require_finite(velocity, "velocity", b);
  require_finite(omega_world, "omega_world", b);
  const double w = orientation.w(), x = orientation.x(), y = orientation.y(), z = orientation.z();
  // Finite, and a squared norm that is not 0 (as Eigen's norm() is not: squares that underflow).
  if (!(std::isfinite(w) && std::isfinite(x) && std::isfinite(y) && std::isfinite(z)) ||
      !(w * w + x * x + y * y + z * z > 0.0))
    refuse_particle(b, "a zero or non-finite orientation quaternion");
  if (!(shape.mass() > 0.0) || !std::isfinite(shape.mass()))
    refuse_particle(b, "a non-positive or non-finite mass");
  const Eigen::Vector3d I = shape.principal_moments();
  if (!(I.x() > 0.0 && I.y() > 0.0 && I.z() > 0.0) || !finite(I))
    refuse_particle(b, "a non-positive or non-finite principal moment");
  for (const PrimarySphere& ps : shape.body_spheres())
    if (!(ps.radius > 0.0) || !std::isfinite(ps.radius) || !finite(ps.center))
      refuse_particle(b, "a primary sphere with a non-positive or non-finite radius or centre");
}

/// Body b (the next) with its state, mass and principal moments; q is unit.
template <class Particle>
void store_body(BodyArrays& bodies, const Particle& shape, std::size_t b,
                const Eigen::Vector3d& position, const Eigen::Quaterniond& q,
                const Eigen::Vector3d& velocity, const Eigen::Vector3d& omega_world) {
  const Eigen::Vector3d I = shape.principal_moments();
  bodies.resize(b + 1);
  bodies.set_position(b, position);
  bodies.set_velocity(b, velocity);
  bodies.set_orientation(b, q);
  bodies.set_omega_world(b, omega_world);
  bodies.set_omega_body(b, q.conjugate() * omega_world);
  bodies.mass[b] = shape.mass();
  bodies.inv_mass[b] = 1.0 / shape.mass();
  bodies.ix[b] = I.x();
  bodies.iy[b] = I.y();
  bodies.iz[b] = I.z();
}

/// Body b's primary spheres (body frame), and the scene's extent with them.
template <class Particle>
void store_spheres(SphereArrays& spheres, SceneExtent& extent, const Particle& shape,
                   std::size_t b) {
  constexpr std::size_t N = Particle::sphere_count;
  const std::size_t s0 = spheres.size();
  spheres.resize(s0 + N);
  const auto& body_spheres = shape.body_spheres();
  double sphere_volume = 0.0, reach = 0.0;
  for (std::size_t k = 0; k < N; ++k) {
    const std::size_t s = s0 + k;
    const PrimarySphere& ps = body_spheres[k];
    spheres.bx[s] = ps.center.x();
    spheres.by[s] = ps.center.y();
    spheres.bz[s] = ps.center.z();
    spheres.radius[s] = ps.radius;
    spheres.owner[s] = static_cast<std::uint32_t>(b);
    sphere_volume += 4.0 / 3.0 * M_PI * ps.radius * ps.radius * ps.radius;
    reach = std::max(reach, ps.center.norm() + ps.radius);
    extent.add_sphere(ps.radius);
  }
  // Without the exact volume, the sum of the sphere volumes bounds the union from above, so the
  // density (which lengthens the Rayleigh time) from below.
  double volume = sphere_volume;
  if constexpr (ShapeWithVolume<Particle>) volume = shape.volume();
  extent.add_body(shape.mass(), volume, reach);
}

/// At initialize(): every body's material names one of the law's `count` (the law may have
/// changed since set_material); user_body(b) is stored body b's add_particle() index.
template <class UserBody>
void check_materials(const std::vector<std::uint32_t>& material, std::size_t count,
                     UserBody&& user_body) {
  for (std::size_t b = 0; b < material.size(); ++b)
    if (material[b] >= count)
      throw std::invalid_argument("grains::Simulation::initialize: particle " +
                                  std::to_string(user_body(static_cast<std::uint32_t>(b))) +
                                  " has material " + std::to_string(material[b]) +
                                  ", but the contact law has " + std::to_string(count) +
                                  "; add it to Materials::materials or set_material another");
}

}  // namespace grains::detail
