#pragma once
// Mean coordination number z (Ferraz, "Random packing dynamics of Σ2v(2π/3)-triplets", Sec. 3):
// two bodies touch when any pair of their primary spheres (one of each) is closer than
//   |x_i - x_j| < r_i + r_j + offset,   offset = 0.15 µm in the paper,
// so z counts near-contacts as well as true overlaps; the offset sets what "near" means.
// Which bodies count (docs/analysis.md): the "centre" bodies are those whose centre of mass lies
// in `region` (closed box); each centre body contributes its number of distinct touching partners,
// wherever the partner lies (inside or outside the region), and
//   z = (sum over centre bodies of their partner counts) / (number of centre bodies).
// Cost: one linked-cell pass over the spheres, O(N); a per-body stamp array deduplicates partners
// (a pair of bodies touching through several sphere pairs counts once) without allocation.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "grains/analysis/body_ranges.hpp"
#include "grains/analysis/cell_list.hpp"
#include "grains/analysis/region.hpp"
#include "grains/state/body_arrays.hpp"
#include "grains/core/message_number.hpp"
#include "grains/analysis/array_lengths.hpp"

namespace grains::analysis {

/// Options of coordination_numbers() and mean_coordination(); fill with designated initialisers.
struct CoordinationOptions {
  double contact_offset = 0.15e-6;  ///< gap added to r_i + r_j below which spheres "touch" [m] (>= 0)
};

/// Number of distinct touching partner bodies of every body 0 .. n_bodies-1 (see the header).
inline std::vector<std::uint32_t> coordination_numbers(const SphereArrays& spheres, std::size_t n_bodies,
                                                       const CoordinationOptions& options = {}) {
  constexpr const char* who = "grains::analysis::coordination_numbers";
  if (!(std::isfinite(options.contact_offset) && options.contact_offset >= 0.0))
    throw std::invalid_argument(std::string(who) + ": contact_offset = " +
                                message_number(options.contact_offset) + " m; it must be finite and >= 0");
  if (spheres.radius.size() != spheres.size() || spheres.owner.size() != spheres.size())
    throw std::invalid_argument(std::string(who) + ": SphereArrays has arrays of unequal length");
  const auto ranges = body_sphere_ranges(spheres.owner, n_bodies, who);
  std::vector<std::uint32_t> count(n_bodies, 0);
  if (spheres.size() == 0) return count;
  const double r_max = *std::max_element(spheres.radius.begin(), spheres.radius.end());
  const double offset = options.contact_offset;
  const double reach = 2.0 * r_max + offset;
  if (!(reach > 0.0)) return count;
  const CellList cells(spheres.x, spheres.y, spheres.z, reach);
  constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> stamp(n_bodies, none);
  for (std::size_t b = 0; b < n_bodies; ++b) {
    const auto me = static_cast<std::uint32_t>(b);
    for (std::size_t s = ranges[b].begin; s < ranges[b].end; ++s) {
      const double rs = spheres.radius[s];
      cells.for_each_within(spheres.x[s], spheres.y[s], spheres.z[s],
                            [&](std::size_t j, double, double, double, double r2) {
                              const std::uint32_t o = spheres.owner[j];
                              if (o == me || stamp[o] == me) return;
                              const double touch = rs + spheres.radius[j] + offset;
                              if (r2 < touch * touch) {
                                stamp[o] = me;
                                ++count[b];
                              }
                            });
    }
  }
  return count;
}

/// Number of sphere-sphere contacts: pairs of primary spheres of different bodies closer than
/// r_i + r_j + contact_offset, each pair once (offset 0: the overlapping pairs, what a DEM code
/// calls its contacts). Reads SphereArrays x, y, z, radius and owner only (any owner order), so
/// it serves data from other codes. One linked-cell pass, O(N).
inline std::size_t sphere_contacts(const SphereArrays& spheres, const CoordinationOptions& options = {}) {
  constexpr const char* who = "grains::analysis::sphere_contacts";
  if (!(std::isfinite(options.contact_offset) && options.contact_offset >= 0.0))
    throw std::invalid_argument(std::string(who) + ": contact_offset = " + message_number(options.contact_offset) +
                                " m; it must be finite and >= 0");
  if (spheres.radius.size() != spheres.size() || spheres.owner.size() != spheres.size())
    throw std::invalid_argument(std::string(who) + ": SphereArrays has arrays of unequal length");
  if (spheres.size() == 0) return 0;
  const double r_max = *std::max_element(spheres.radius.begin(), spheres.radius.end());
  const double reach = 2.0 * r_max + options.contact_offset;
  if (!(reach > 0.0)) return 0;
  const CellList cells(spheres.x, spheres.y, spheres.z, reach);
  std::size_t n = 0;
  for (std::size_t s = 0; s < spheres.size(); ++s) {
    const double rs = spheres.radius[s];
    cells.for_each_within(spheres.x[s], spheres.y[s], spheres.z[s],
                          [&](std::size_t j, double, double, double, double r2) {
                            if (j <= s || spheres.owner[j] == spheres.owner[s]) return;
                            const double touch = rs + spheres.radius[j] + options.contact_offset;
                            if (r2 < touch * touch) ++n;
                          });
  }
  return n;
}

/// Result of mean_coordination().
struct CoordinationResult {
  double mean = 0.0;               ///< z [-]; NaN when no body centre lies in the region
  std::size_t bodies = 0;          ///< centre bodies counted [-]
  std::size_t partner_sum = 0;     ///< sum of their partner counts [-]
};

/// Mean coordination number z over the bodies whose centre of mass lies in `region`.
inline CoordinationResult mean_coordination(const SphereArrays& spheres, const BodyArrays& bodies,
                                            const AxisBox& region, const CoordinationOptions& options = {}) {
  region.validate("grains::analysis::mean_coordination: region");
  require_lengths("grains::analysis::mean_coordination", "BodyArrays", bodies.size(),
                  {{"y", bodies.y.size()}, {"z", bodies.z.size()}});
  const auto count = coordination_numbers(spheres, bodies.size(), options);
  CoordinationResult res;
  for (std::size_t b = 0; b < bodies.size(); ++b)
    if (region.contains(bodies.x[b], bodies.y[b], bodies.z[b])) {
      ++res.bodies;
      res.partner_sum += count[b];
    }
  res.mean = res.bodies ? static_cast<double>(res.partner_sum) / static_cast<double>(res.bodies)
                        : std::numeric_limits<double>::quiet_NaN();
  return res;
}

}  // namespace grains::analysis
