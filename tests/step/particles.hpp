#pragma once
// Small particle types for the contact and step tests, independent of grains' own particle
// headers: a solid sphere and a regular tetrahedron of four equal spheres (isotropic inertia, so
// the isotropic rotation path applies, and it stands on three feet, so it cannot roll).
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <grains/particle/primary_sphere.hpp>
#include <grains/rotation/default.hpp>  // the anisotropic particles turn with it

namespace grains::test {

struct SolidSphere {
  static constexpr std::size_t sphere_count = 1;
  static constexpr bool isotropic = true;
  double r = 1e-7;       ///< radius [m]
  double rho = 1672.91;  ///< density [kg/m^3]
  double volume() const { return 4.0 / 3.0 * M_PI * r * r * r; }
  double mass() const { return rho * volume(); }
  Eigen::Vector3d principal_moments() const {
    return Eigen::Vector3d::Constant(0.4 * mass() * r * r);
  }
  std::array<PrimarySphere, 1> body_spheres() const { return {PrimarySphere{{0, 0, 0}, r}}; }
  double bounding_radius() const { return r; }
};

/// Four spheres of radius r at the vertices of a regular tetrahedron of edge 2r (touching, not
/// overlapping). Inertia of a regular tetrahedron of point masses is isotropic: (2/3) M rho^2 with
/// rho = edge sqrt(3/8) the vertex distance, plus 2/5 m r^2 per sphere.
struct Tetra {
  static constexpr std::size_t sphere_count = 4;
  static constexpr bool isotropic = true;
  double r = 1e-3;    ///< sphere radius [m]
  double rho = 2500;  ///< density [kg/m^3]
  double sphere_mass() const { return rho * 4.0 / 3.0 * M_PI * r * r * r; }
  double volume() const { return 4.0 * 4.0 / 3.0 * M_PI * r * r * r; }
  double mass() const { return 4.0 * sphere_mass(); }
  double vertex_distance() const { return 2.0 * r * std::sqrt(3.0 / 8.0); }
  Eigen::Vector3d principal_moments() const {
    const double rv = vertex_distance();
    return Eigen::Vector3d::Constant(2.0 / 3.0 * mass() * rv * rv +
                                     4.0 * 0.4 * sphere_mass() * r * r);
  }
  /// Three feet in the plane z = -h/4 (h the tetrahedron's height), apex up.
  std::array<PrimarySphere, 4> body_spheres() const {
    const double a = 2.0 * r, h = a * std::sqrt(2.0 / 3.0), rc = a / std::sqrt(3.0);
    std::array<PrimarySphere, 4> s;
    for (int k = 0; k < 3; ++k) {
      const double phi = 2.0 * M_PI * k / 3.0;
      s[k] = PrimarySphere{{rc * std::cos(phi), rc * std::sin(phi), -0.25 * h}, r};
    }
    s[3] = PrimarySphere{{0, 0, 0.75 * h}, r};
    return s;
  }
  double bounding_radius() const { return vertex_distance() + r; }
  /// Height of the centre of mass above a plane the three feet stand on [m].
  double rest_height() const { return 0.25 * 2.0 * r * std::sqrt(2.0 / 3.0) + r; }
};

}  // namespace grains::test

namespace grains::test {

/// Three spheres of radius r touching in an equilateral triangle (flat, like a triplet lying
/// down): unequal principal moments (I_z = 2 I_x for the point masses), so it needs a rotation
/// integrator; it rests stably on its three feet.
struct FlatTriangle {
  static constexpr std::size_t sphere_count = 3;
  static constexpr bool isotropic = false;
  double r = 1e-3;    ///< sphere radius [m]
  double rho = 2500;  ///< density [kg/m^3]
  double sphere_mass() const { return rho * 4.0 / 3.0 * M_PI * r * r * r; }
  double volume() const { return 3.0 * 4.0 / 3.0 * M_PI * r * r * r; }
  double mass() const { return 3.0 * sphere_mass(); }
  double ring() const { return 2.0 * r / std::sqrt(3.0); }
  Eigen::Vector3d principal_moments() const {
    const double m = sphere_mass(), own = 0.4 * m * r * r, rc = ring();
    return {1.5 * m * rc * rc + 3 * own, 1.5 * m * rc * rc + 3 * own, 3.0 * m * rc * rc + 3 * own};
  }
  std::array<PrimarySphere, 3> body_spheres() const {
    std::array<PrimarySphere, 3> s;
    for (int k = 0; k < 3; ++k) {
      const double phi = 2.0 * M_PI * k / 3.0;
      s[k] = PrimarySphere{{ring() * std::cos(phi), ring() * std::sin(phi), 0.0}, r};
    }
    return s;
  }
  double bounding_radius() const { return ring() + r; }
};

}  // namespace grains::test

namespace grains::test {

/// The paper's Sigma2v(2 pi / 3) triplet (b = 0.2 um vertex sphere, two a = 0.1 um spheres at
/// d = 0.225 um, bond angle 2 pi / 3) with the exact union volume for its mass; the inertia is the
/// sum over the spheres (lenses counted twice), good enough for time-step tests only.
struct PaperTriplet {
  static constexpr std::size_t sphere_count = 3;
  static constexpr bool isotropic = false;
  static constexpr double a = 1e-7, b = 2e-7, d = 0.75 * (a + b), rho = 1672.91;
  double volume() const {
    const double h = a + b - d;
    return 4.0 * M_PI / 3.0 * (2 * a * a * a + b * b * b) -
           M_PI * h * h * (d * d + 2 * a * d - 3 * a * a + 2 * b * d + 6 * a * b - 3 * b * b) /
               (6 * d);
  }
  double mass() const { return rho * volume(); }
  std::array<PrimarySphere, 3> raw() const {
    const double half = M_PI / 3.0;  // half the bond angle
    return {PrimarySphere{{0, 0, 0}, b},
            PrimarySphere{{d * std::sin(half), -d * std::cos(half), 0}, a},
            PrimarySphere{{-d * std::sin(half), -d * std::cos(half), 0}, a}};
  }
  Eigen::Vector3d com() const {
    const double mb = b * b * b, ma = a * a * a;
    return (ma * (raw()[1].center + raw()[2].center)) / (mb + 2 * ma);
  }
  std::array<PrimarySphere, 3> body_spheres() const {
    auto s = raw();
    for (auto& p : s) p.center -= com();
    return s;
  }
  Eigen::Vector3d principal_moments() const {
    Eigen::Vector3d I = Eigen::Vector3d::Zero();
    for (const auto& p : body_spheres()) {
      const double m = rho * 4.0 / 3.0 * M_PI * p.radius * p.radius * p.radius;
      const Eigen::Vector3d c = p.center;
      I += Eigen::Vector3d(c.y() * c.y() + c.z() * c.z(), c.x() * c.x() + c.z() * c.z(),
                           c.x() * c.x() + c.y() * c.y()) *
               m +
           Eigen::Vector3d::Constant(0.4 * m * p.radius * p.radius);
    }
    return I;
  }
  double bounding_radius() const {
    double r = 0;
    for (const auto& p : body_spheres()) r = std::max(r, p.center.norm() + p.radius);
    return r;
  }
};

}  // namespace grains::test
