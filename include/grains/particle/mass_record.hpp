#pragma once
// grains::MassProperties, the record of a body's mass properties, and how it was obtained, apart
// from their computation (particle/mass_properties.hpp) so that a plain sphere names them
// without parsing it.
#include <Eigen/Core>
#include <cstddef>
#include <cstdio>
#include <string>

namespace grains {

/// How MassProperties were obtained.
enum class MassMethod {
  exact_pairwise,  ///< analytic inclusion-exclusion with lenses; exact to rounding
  numerical,       ///< analytic slices integrated by adaptive Gauss-Legendre (three-sphere overlap)
};

/// Mass properties of a union of spheres of uniform density.
struct MassProperties {
  double volume = 0.0;                                       ///< [m^3]
  double mass = 0.0;                                         ///< [kg]
  Eigen::Vector3d center_of_mass = Eigen::Vector3d::Zero();  ///< [m] input frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  ///< [kg m^2] about the COM, input frame
  MassMethod method = MassMethod::exact_pairwise;     ///< how it was computed
  /// [-] 0 for exact_pairwise (rounding only). For numerical, with eps this value:
  /// |dV| <= eps V, |dm| <= eps m, |d COM| <= eps L, |d I_ab| <= eps max_c I_cc, where
  /// L = max_i (|c_i - COM| + r_i) is the bounding radius about the COM.
  double relative_error_bound = 0.0;
};

namespace detail::mass {

/// v with 9 significant digits (what std::ostream writes at precision 9: printf's %.9g).
[[gnu::cold]] inline std::string format_value(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", v);
  return text;
}

}  // namespace detail::mass

}  // namespace grains
