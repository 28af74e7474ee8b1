#pragma once
// Clump<N>: N primary spheres rigidly fixed in a body frame whose origin is the centre of mass of
// their union and whose axes are its principal axes (ascending principal moments).
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cstddef>
#include <grains/particle/mass_properties.hpp>
#include <grains/particle/primary_sphere.hpp>
#include <grains/rotation/default.hpp>  // a clump scene that names no rotation scheme turns with it
#include <span>
#include <stdexcept>
#include <string>

namespace grains {

/// A rigid particle of N primary spheres of one density. Mass properties are those of the union
/// of the spheres (grains::mass_properties). Body frame: origin at the COM, axes the principal
/// axes in ascending order of moment, right-handed.
template <std::size_t N>
class Clump {
  static_assert(N >= 1, "grains::Clump<N>: a clump needs at least one primary sphere (N >= 1)");

 public:
  static constexpr std::size_t sphere_count = N;
  /// Never promised for a clump: even symmetric clumps are integrated with Euler coupling.
  static constexpr bool isotropic = false;

  /// `spheres_any_frame`: centres [m] and radii [m] in any frame; `density` [kg/m^3].
  /// Throws std::invalid_argument if spheres.size() != N or the input is invalid.
  Clump(std::span<const PrimarySphere> spheres_any_frame, double density,
        MassPropertiesOptions options = {}) {
    if (spheres_any_frame.size() != N)
      throw std::invalid_argument("grains::Clump<" + std::to_string(N) + ">: got " +
                                  std::to_string(spheres_any_frame.size()) +
                                  " spheres; pass exactly " + std::to_string(N));
    props_ = grains::mass_properties(spheres_any_frame, density, options);
    com_ = props_.center_of_mass;

    // Eigen-decompose the inertia scaled to order one (SelfAdjointEigenSolver scales too; this
    // keeps the scale-free intent explicit for I ~ 1e-30 kg m^2).
    const double scale = props_.inertia.trace();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(props_.inertia / scale);
    Eigen::Matrix3d R = eig.eigenvectors();
    if (R.determinant() < 0.0) R.col(2) = -R.col(2);
    // Through the quaternion, so the frame is orthonormal to rounding even for repeated moments.
    body_to_input_ = Eigen::Quaterniond(R).normalized();
    R = body_to_input_.toRotationMatrix();
    principal_moments_ = scale * eig.eigenvalues();

    max_radius_ = spheres_any_frame[0].radius;
    min_radius_ = spheres_any_frame[0].radius;
    bounding_radius_ = 0.0;
    for (std::size_t i = 0; i < N; ++i) {
      const PrimarySphere& s = spheres_any_frame[i];
      body_spheres_[i].center = R.transpose() * (s.center - com_);
      body_spheres_[i].radius = s.radius;
      bounding_radius_ = std::max(bounding_radius_, body_spheres_[i].center.norm() + s.radius);
      max_radius_ = std::max(max_radius_, s.radius);
      min_radius_ = std::min(min_radius_, s.radius);
    }
  }

  double mass() const noexcept { return props_.mass; }      ///< [kg]
  double volume() const noexcept { return props_.volume; }  ///< [m^3]
  /// [kg m^2], ascending; the body frame is the principal-axes frame.
  const Eigen::Vector3d& principal_moments() const noexcept { return principal_moments_; }
  /// Centres [m] in the body frame (origin at the COM) and radii [m].
  const std::array<PrimarySphere, N>& body_spheres() const noexcept { return body_spheres_; }
  /// Rotation body frame -> input frame (det +1): x_input = R x_body + center_of_mass_input().
  const Eigen::Quaterniond& body_to_input() const noexcept { return body_to_input_; }
  /// COM in the input frame [m].
  const Eigen::Vector3d& center_of_mass_input() const noexcept { return com_; }
  /// max_i |c_i| + r_i in the body frame [m].
  double bounding_radius() const noexcept { return bounding_radius_; }
  double max_sphere_radius() const noexcept { return max_radius_; }  ///< [m]
  double min_sphere_radius() const noexcept { return min_radius_; }  ///< [m]
  /// Mass properties in the input frame.
  const MassProperties& mass_properties() const noexcept { return props_; }

 private:
  MassProperties props_;
  Eigen::Vector3d com_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d principal_moments_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond body_to_input_ = Eigen::Quaterniond::Identity();
  std::array<PrimarySphere, N> body_spheres_{};
  double bounding_radius_ = 0.0;
  double max_radius_ = 0.0;
  double min_radius_ = 0.0;
};

}  // namespace grains
