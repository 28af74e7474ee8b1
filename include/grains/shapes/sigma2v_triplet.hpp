#pragma once
// The Σ2v(θ) triplet of Ferraz, "Random packing dynamics of Σ2v(2π/3)-triplets": one large sphere
// (radius b) at the vertex and two small spheres (radius a) at distance d from it, bond angle θ,
// C2v symmetry like a water molecule (paper Sec. 2 and Table 1).
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <grains/particle/mass_properties.hpp>
#include <grains/particle/primary_sphere.hpp>
#include <numbers>
#include <stdexcept>
#include <string>

namespace grains::shapes {

/// Spheres of a Σ2v triplet: [0] radius b at the origin, [1] and [2] radius a at
/// d (cos(θ/2), ±sin(θ/2), 0): in the x-y plane, symmetric about the x axis.
/// a, b, d [m] finite and > 0; θ [rad] in (0, π]; d <= a + b (the small spheres must touch or
/// overlap the large one). Throws std::invalid_argument naming the bad argument.
inline std::array<PrimarySphere, 3> sigma2v_triplet(double a, double b, double d, double theta) {
  using detail::mass::format_value;
  const auto positive = [](const char* name, const char* unit, double v) {
    if (!(std::isfinite(v) && v > 0.0))
      throw std::invalid_argument(std::string("grains::shapes::sigma2v_triplet: ") + name + " = " +
                                  format_value(v) + " " + unit +
                                  " is invalid; it must be finite and > 0");
  };
  positive("a (small radius)", "m", a);
  positive("b (large radius)", "m", b);
  positive("d (bond length)", "m", d);
  if (!(std::isfinite(theta) && theta > 0.0 && theta <= std::numbers::pi))
    throw std::invalid_argument("grains::shapes::sigma2v_triplet: theta = " + format_value(theta) +
                                " rad is invalid; the bond angle must lie in (0, pi]");
  if (d > a + b)
    throw std::invalid_argument("grains::shapes::sigma2v_triplet: d = " + format_value(d) +
                                " m exceeds a + b = " + format_value(a + b) +
                                " m, so the small spheres are detached; use d <= a + b");
  const double c = std::cos(0.5 * theta);
  const double s = std::sin(0.5 * theta);
  return {PrimarySphere{Eigen::Vector3d::Zero(), b},
          PrimarySphere{Eigen::Vector3d(d * c, d * s, 0.0), a},
          PrimarySphere{Eigen::Vector3d(d * c, -d * s, 0.0), a}};
}

/// The paper's triplet (Table 1 and Sec. 2 of Ferraz): d = 3/4 (a + b), θ = 2π/3.
namespace paper_triplet {
inline constexpr double a = 0.1e-6;    ///< small-sphere radius [m]
inline constexpr double b = 0.2e-6;    ///< large-sphere radius [m]
inline constexpr double d = 0.225e-6;  ///< bond length, centre to centre [m]
inline constexpr double theta = 2.0 * std::numbers::pi / 3.0;  ///< bond angle [rad]
inline constexpr double density = 1672.91;                     ///< [kg/m^3]
/// sigma2v_triplet(a, b, d, theta).
inline std::array<PrimarySphere, 3> spheres() { return sigma2v_triplet(a, b, d, theta); }
}  // namespace paper_triplet

}  // namespace grains::shapes
