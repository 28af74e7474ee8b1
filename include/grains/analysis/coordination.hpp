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

namespace detail {
/// visit(s, j) for every ordered pair of primary spheres of different bodies closer than
/// r_s + r_j + contact_offset, s in storage order (so a body's contiguous spheres come together),
/// after checking the options and the array lengths. One linked-cell pass, O(N).
template <class Visit>
void for_each_touching(const SphereArrays& spheres, const CoordinationOptions& options, const char* who,
                       Visit&& visit) {
  if (!(std::isfinite(options.contact_offset) && options.contact_offset >= 0.0))
    throw std::invalid_argument(std::string(who) + ": contact_offset = " +
                                message_number(options.contact_offset) + " m; it must be finite and >= 0");
  require_lengths(who, "SphereArrays", spheres.size(),
                  {{"radius", spheres.radius.size()}, {"owner", spheres.owner.size()}});
  if (spheres.size() == 0) return;
  const double offset = options.contact_offset;
  const double reach = 2.0 * *std::max_element(spheres.radius.begin(), spheres.radius.end()) + offset;
  if (!(reach > 0.0)) return;
  const CellList cells(spheres.x, spheres.y, spheres.z, reach);
  for (std::size_t s = 0; s < spheres.size(); ++s) {
    const double rs = spheres.radius[s];
    const std::uint32_t me = spheres.owner[s];
    cells.for_each_within(spheres.x[s], spheres.y[s], spheres.z[s],
                          [&](std::size_t j, double, double, double, double r2) {
                            if (spheres.owner[j] == me) return;
                            const double touch = rs + spheres.radius[j] + offset;
                            if (r2 < touch * touch) visit(s, j);
                          });
  }
}
}  // namespace detail

/// Number of distinct touching partner bodies of every body 0 .. n_bodies-1 (see the header).
inline std::vector<std::uint32_t> coordination_numbers(const SphereArrays& spheres, std::size_t n_bodies,
                                                       const CoordinationOptions& options = {}) {
  constexpr const char* who = "grains::analysis::coordination_numbers";
  require_lengths(who, "SphereArrays", spheres.size(), {{"owner", spheres.owner.size()}});
  body_sphere_ranges(spheres.owner, n_bodies, who);  // owners in range, each body's spheres contiguous
  std::vector<std::uint32_t> count(n_bodies, 0);
  // A partner is counted once per body: stamp[o] = the body that last counted o (its spheres are
  // visited together).
  std::vector<std::uint32_t> stamp(n_bodies, std::numeric_limits<std::uint32_t>::max());
  detail::for_each_touching(spheres, options, who, [&](std::size_t s, std::size_t j) {
    const std::uint32_t me = spheres.owner[s], o = spheres.owner[j];
    if (stamp[o] == me) return;
    stamp[o] = me;
    ++count[me];
  });
  return count;
}

/// Number of sphere-sphere contacts: pairs of primary spheres of different bodies closer than
/// r_i + r_j + contact_offset, each pair once (offset 0: the overlapping pairs, what a DEM code
/// calls its contacts). Reads SphereArrays x, y, z, radius and owner only (any owner order), so
/// it serves data from other codes. One linked-cell pass, O(N).
inline std::size_t sphere_contacts(const SphereArrays& spheres, const CoordinationOptions& options = {}) {
  std::size_t n = 0;
  detail::for_each_touching(spheres, options, "grains::analysis::sphere_contacts",
                            [&](std::size_t s, std::size_t j) { n += j > s; });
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
