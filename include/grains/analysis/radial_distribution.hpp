#pragma once
// Radial distribution function g(r) of primary-sphere centres (Ferraz, "Random packing dynamics
// of Σ2v(2π/3)-triplets", Sec. 3: δr = 0.01 µm, 100 shells, reference particles in the bulk 1 µm
// in from each wall). Definition and normalisation (docs/analysis.md):
//   g(r_k) = C_k / (N_ref ρ V_k),   V_k = 4π/3 ((k+1)^3 - k^3) δr^3,   r_k = (k + 1/2) δr,
// C_k = number of ordered pairs (i, j), i a reference sphere (centre in `reference_region`), j any
// other sphere anywhere, with k δr <= |x_i - x_j| < (k+1) δr; ρ = N_ref / V(reference_region), the
// ideal-gas number density of sphere centres measured in the region itself (or options.density).
// No edge correction is applied: the shells around every reference sphere must lie inside the
// material, i.e. the region must stand at least r_max = shells δr inside the walls and the free
// surface; with the paper's 1 µm bulk inset and r_max = 1 µm this holds exactly. Intra-body pairs
// count by default: the paper's peak at d = 0.225 µm is the triplet's own bond.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/analysis/radius_query.hpp>
#include <grains/analysis/region.hpp>
#include <grains/core/message_number.hpp>
#include <grains/state/body_arrays.hpp>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace grains::analysis {

/// Options of radial_distribution(); fill with designated initialisers.
struct RadialDistributionOptions {
  double shell_width = 0.01e-6;                  ///< δr [m] (> 0)
  std::size_t shells = 100;                      ///< number of shells [-] (> 0); r_max = shells δr
  bool include_intra_body = true;                ///< count pairs of spheres of the same body
  std::optional<double> density = std::nullopt;  ///< ρ [1/m^3]; default N_ref / V(region)
};

/// g(r) and what it was built from.
struct RadialDistribution {
  std::vector<double> r;              ///< shell centres (k + 1/2) δr [m]
  std::vector<double> g;              ///< g(r_k) [-]
  std::vector<double> pairs;          ///< C_k, ordered pairs counted per shell [-]
  double density = 0.0;               ///< ρ used [1/m^3]
  std::size_t reference_spheres = 0;  ///< N_ref [-]
  double shell_width = 0.0;           ///< δr [m]
};

/// The paper's bulk region: `inset` [m] (default 1 µm) in from each wall of `container` and below
/// the top of the bed `top_height` [m] (e.g. PackingFractionResult::region.hi.z()), so that shells
/// up to r_max = inset need no edge correction. Throws std::invalid_argument when nothing is left.
inline AxisBox bulk_region(const AxisBox& container, double top_height, double inset = 1e-6) {
  AxisBox b = container.shrunk(inset);
  b.hi.z() = top_height - inset;
  b.validate(
      "grains::analysis::bulk_region (container shrunk by inset, top at top_height - inset)");
  return b;
}

/// g(r) of the sphere centres with reference spheres in `reference_region` (see the header). O(N)
/// for bounded density (linked cells of edge r_max). Throws std::invalid_argument on bad options,
/// and when no sphere centre lies in the region.
inline RadialDistribution radial_distribution(const SphereArrays& spheres,
                                              const AxisBox& reference_region,
                                              const RadialDistributionOptions& options = {}) {
  constexpr const char* who = "grains::analysis::radial_distribution";
  reference_region.validate(std::string(who) + ": reference_region");
  if (!(std::isfinite(options.shell_width) && options.shell_width > 0.0))
    throw std::invalid_argument(std::string(who) +
                                ": shell_width = " + message_number(options.shell_width) +
                                " m; it must be finite and > 0");
  if (options.shells == 0)
    throw std::invalid_argument(std::string(who) + ": shells = 0; ask for at least one shell");
  if (options.density && !(std::isfinite(*options.density) && *options.density > 0.0))
    throw std::invalid_argument(std::string(who) +
                                ": density = " + message_number(*options.density) +
                                " 1/m^3; it must be finite and > 0");
  if (spheres.owner.size() != spheres.size())
    throw std::invalid_argument(std::string(who) + ": SphereArrays has arrays of unequal length");

  const double dr = options.shell_width;
  const std::size_t nk = options.shells;
  const double r_max = dr * static_cast<double>(nk);
  RadialDistribution out;
  out.shell_width = dr;
  out.pairs.assign(nk, 0.0);
  std::vector<std::uint64_t> counts(nk, 0);
  const RadiusQuery cells(spheres.x, spheres.y, spheres.z, r_max);
  const double inv_dr = 1.0 / dr;
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    if (!reference_region.contains(spheres.x[i], spheres.y[i], spheres.z[i])) continue;
    ++out.reference_spheres;
    const std::uint32_t me = spheres.owner[i];
    cells.for_each_within(spheres.x[i], spheres.y[i], spheres.z[i],
                          [&](std::size_t j, double, double, double, double r2) {
                            if (j == i || (!options.include_intra_body && spheres.owner[j] == me))
                              return;
                            const auto k = static_cast<std::size_t>(std::sqrt(r2) * inv_dr);
                            if (k < nk) ++counts[k];
                          });
  }
  if (out.reference_spheres == 0)
    throw std::invalid_argument(
        std::string(who) +
        ": no sphere centre lies in reference_region; enlarge it or check the units");
  out.density = options.density
                    ? *options.density
                    : static_cast<double>(out.reference_spheres) / reference_region.volume();
  out.r.resize(nk);
  out.g.resize(nk);
  const double norm = static_cast<double>(out.reference_spheres) * out.density;
  for (std::size_t k = 0; k < nk; ++k) {
    const double a = static_cast<double>(k) * dr, b = a + dr;
    const double shell = 4.0 / 3.0 * std::numbers::pi * (b * b * b - a * a * a);
    out.r[k] = a + 0.5 * dr;
    out.pairs[k] = static_cast<double>(counts[k]);
    out.g[k] = out.pairs[k] / (norm * shell);
  }
  return out;
}

}  // namespace grains::analysis
