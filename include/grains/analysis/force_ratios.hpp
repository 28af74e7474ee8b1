#pragma once
// Force ratios (Ferraz, "Random packing dynamics of Σ2v(2π/3)-triplets", Figs. 8-9):
//   ζ_n,i  = |sum_j F_n,ij| / (m_i g)   (normal contact forces on body i, vector sum),
//   ζ_LJ,i = |sum_j F_LJ,ij| / (m_i g)  (long-range forces on body i, vector sum),
// i.e. the magnitude of a per-body force vector in units of the body's weight. The functor is the
// same for both: the caller passes the per-body force components it accumulated separately
// (contact normal part, long-range part), so any force family can be reported this way.
#include <cmath>
#include <cstddef>
#include <grains/analysis/region.hpp>
#include <grains/core/message_number.hpp>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace grains::analysis {

/// ζ_i = |(fx_i, fy_i, fz_i)| / (mass_i g) for every body into `out` (all spans one per body);
/// forces [N], mass [kg] (> 0), g [m/s^2] (> 0). ζ is dimensionless.
inline void force_ratios(std::span<const double> fx, std::span<const double> fy,
                         std::span<const double> fz, std::span<const double> mass, double g,
                         std::span<double> out) {
  constexpr const char* who = "grains::analysis::force_ratios";
  const std::size_t n = fx.size();
  if (fy.size() != n || fz.size() != n || mass.size() != n || out.size() != n)
    throw std::invalid_argument(std::string(who) +
                                ": fx, fy, fz, mass and out must have one entry per body");
  if (!(std::isfinite(g) && g > 0.0))
    throw std::invalid_argument(std::string(who) + ": g = " + message_number(g) +
                                " m/s^2; the weight scale needs finite g > 0");
  for (std::size_t i = 0; i < n; ++i)
    if (!(std::isfinite(mass[i]) && mass[i] > 0.0))
      throw std::invalid_argument(std::string(who) + ": mass of body " + std::to_string(i) + " = " +
                                  message_number(mass[i]) + " kg; masses must be finite and > 0");
  for (std::size_t i = 0; i < n; ++i)
    out[i] = std::sqrt(fx[i] * fx[i] + fy[i] * fy[i] + fz[i] * fz[i]) / (mass[i] * g);
}

/// force_ratios() of the bodies whose centre (x, y, z) [m] lies in `region`, in body order.
inline std::vector<double> force_ratios_in_region(
    std::span<const double> fx, std::span<const double> fy, std::span<const double> fz,
    std::span<const double> mass, double g, std::span<const double> x, std::span<const double> y,
    std::span<const double> z, const AxisBox& region) {
  region.validate("grains::analysis::force_ratios_in_region: region");
  if (x.size() != fx.size() || y.size() != fx.size() || z.size() != fx.size())
    throw std::invalid_argument(
        "grains::analysis::force_ratios_in_region: positions must have one entry per body");
  std::vector<double> all(fx.size());
  force_ratios(fx, fy, fz, mass, g, all);
  std::vector<double> out;
  out.reserve(all.size());
  for (std::size_t i = 0; i < all.size(); ++i)
    if (region.contains(x[i], y[i], z[i])) out.push_back(all[i]);
  return out;
}

}  // namespace grains::analysis
