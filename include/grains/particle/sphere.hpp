#pragma once
// Sphere: the plain spherical particle (one primary sphere at the COM), I = 2/5 m r^2.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstddef>
#include <grains/particle/mass_record.hpp>
#include <grains/particle/primary_sphere.hpp>
#include <numbers>
#include <stdexcept>

namespace grains {

/// A homogeneous sphere. Its principal moments are equal, so `isotropic` lets Simulation drop
/// the gyroscopic term of Euler's equations.
class Sphere {
 public:
  static constexpr std::size_t sphere_count = 1;
  static constexpr bool isotropic = true;

  /// `radius` [m], `density` [kg/m^3]; both finite and > 0, else std::invalid_argument.
  Sphere(double radius, double density) {
    if (!(std::isfinite(radius) && radius > 0.0))
      throw std::invalid_argument("grains::Sphere: radius " + detail::mass::format_value(radius) +
                                  " m is invalid; it must be finite and > 0");
    if (!(std::isfinite(density) && density > 0.0))
      throw std::invalid_argument("grains::Sphere: density " + detail::mass::format_value(density) +
                                  " kg/m^3 is invalid; it must be finite and > 0");
    spheres_[0] = PrimarySphere{Eigen::Vector3d::Zero(), radius};
    props_.volume = 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
    props_.mass = density * props_.volume;
    const double moment = 0.4 * props_.mass * radius * radius;
    moments_ = Eigen::Vector3d::Constant(moment);
    props_.center_of_mass = Eigen::Vector3d::Zero();
    props_.inertia = moment * Eigen::Matrix3d::Identity();
    props_.method = MassMethod::exact_pairwise;
    props_.relative_error_bound = 0.0;
  }

  double mass() const noexcept { return props_.mass; }      ///< [kg]
  double volume() const noexcept { return props_.volume; }  ///< [m^3]
  /// 2/5 m r^2, three times [kg m^2].
  const Eigen::Vector3d& principal_moments() const noexcept { return moments_; }
  /// The one primary sphere, at the origin of the body frame [m].
  const std::array<PrimarySphere, 1>& body_spheres() const noexcept { return spheres_; }
  double bounding_radius() const noexcept { return spheres_[0].radius; }    ///< [m]
  double max_sphere_radius() const noexcept { return spheres_[0].radius; }  ///< [m]
  double min_sphere_radius() const noexcept { return spheres_[0].radius; }  ///< [m]
  /// Identity: the body frame is the input frame.
  const Eigen::Quaterniond& body_to_input() const noexcept { return identity_; }
  /// Zero [m].
  const Eigen::Vector3d& center_of_mass_input() const noexcept { return props_.center_of_mass; }
  /// Same record as Clump::mass_properties() (method exact_pairwise, bound 0).
  const MassProperties& mass_properties() const noexcept { return props_; }

 private:
  MassProperties props_;
  Eigen::Vector3d moments_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond identity_ = Eigen::Quaterniond::Identity();
  std::array<PrimarySphere, 1> spheres_{};
};

}  // namespace grains
