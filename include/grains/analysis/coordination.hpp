#pragma once
// Mean coordination number z (Ferraz, "Random packing dynamics of Σ2v(2π/3)-triplets", Sec. 3):
// two bodies touch when any pair of their primary spheres (one of each) is closer than
//   |x_i - x_j| < r_i + r_j + offset,   offset = 0.15 µm in the paper,
// so z counts near-contacts as well as true overlaps; the offset sets what "near" means. The
// relative form |x_i - x_j| < ratio (r_i + r_j) replaces it when `contact_ratio` is given.
// Which bodies count (docs/analysis.md): the "centre" bodies are those whose centre of mass lies
// in `region` (closed box); each centre body contributes its number of distinct touching partners,
// by default wherever the partner lies (inside or outside the region; `partners_in_region`: only
// partners whose centre lies in it too), and
//   z = (sum over centre bodies of their partner counts) / (number of centre bodies).
// Walls are no partners by default; with `walls` (the container) each face plane that a sphere of
// the body reaches by the same rule (distance from the centre to the plane < r + offset, or
// < ratio r) counts as one more partner.
// Cost: one linked-cell pass over the spheres, O(N); a per-body stamp array deduplicates partners
// (a pair of bodies touching through several sphere pairs counts once) without allocation.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/analysis/array_lengths.hpp>
#include <grains/analysis/body_ranges.hpp>
#include <grains/analysis/radius_query.hpp>
#include <grains/analysis/region.hpp>
#include <grains/core/message_number.hpp>
#include <grains/state/body_arrays.hpp>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace grains::analysis {

/// Options of coordination_numbers() and mean_coordination(); fill with designated initialisers.
struct CoordinationOptions {
  double contact_offset =
      0.15e-6;  ///< gap added to r_i + r_j below which spheres "touch" [m] (>= 0)
  /// Relative rule instead of the offset: spheres touch when |x_i - x_j| < contact_ratio (r_i +
  /// r_j)
  /// [-] (finite, > 0); when given, contact_offset is not read.
  std::optional<double> contact_ratio = std::nullopt;
  /// The container's walls [m]: when given, each of the box's six face planes that a sphere of a
  /// body reaches (centre-to-plane distance < r + contact_offset, or < contact_ratio r) counts as
  /// one partner of that body. Not given (the default): walls are no partners.
  std::optional<AxisBox> walls = std::nullopt;
  /// mean_coordination only: count only partner bodies whose centre of mass lies in the region
  /// (false, the default: partners anywhere). Walls, when counted, are partners either way.
  bool partners_in_region = false;
};

namespace detail {
/// The touching rule of `options`, checked: d < scale (r_i + r_j) + offset.
struct TouchRule {
  double scale = 1.0;   ///< [-]
  double offset = 0.0;  ///< [m]
  double sphere_pair(double ri, double rj) const noexcept {
    return scale * (ri + rj) + offset;
  }                                                                    ///< [m]
  double wall(double r) const noexcept { return scale * r + offset; }  ///< [m]
};
inline TouchRule touch_rule(const CoordinationOptions& options, const std::string& who) {
  if (options.contact_ratio) {
    if (!(std::isfinite(*options.contact_ratio) && *options.contact_ratio > 0.0))
      throw std::invalid_argument(who +
                                  ": contact_ratio = " + message_number(*options.contact_ratio) +
                                  "; it must be finite and > 0");
    return {*options.contact_ratio, 0.0};
  }
  if (!(std::isfinite(options.contact_offset) && options.contact_offset >= 0.0))
    throw std::invalid_argument(who +
                                ": contact_offset = " + message_number(options.contact_offset) +
                                " m; it must be finite and >= 0");
  return {1.0, options.contact_offset};
}

/// Every sphere in storage order: order(n, f) calls f(s) for s = 0 .. n-1.
struct AllSpheres {
  template <class F>
  void operator()(std::size_t n, F&& f) const {
    for (std::size_t s = 0; s < n; ++s) f(s);
  }
};

/// visit(s, j) for every ordered pair of primary spheres of different bodies that touch by the
/// rule of `options`, s in the order `order` gives (order(n, f) calls f(s) for the spheres s to
/// visit, a body's spheres together; AllSpheres: storage order), j among all spheres, after
/// checking the options and the array lengths. One linked-cell pass, O(N).
template <class Visit, class Order = AllSpheres>
void for_each_touching(const SphereArrays& spheres, const CoordinationOptions& options,
                       const char* who, Visit&& visit, Order&& order = {}) {
  const TouchRule rule = touch_rule(options, who);
  require_lengths(who, "SphereArrays", spheres.size(),
                  {{"radius", spheres.radius.size()}, {"owner", spheres.owner.size()}});
  if (spheres.size() == 0) return;
  const double r_max = *std::max_element(spheres.radius.begin(), spheres.radius.end());
  const double reach = rule.sphere_pair(r_max, r_max);
  if (!(reach > 0.0)) return;
  const RadiusQuery cells(spheres.x, spheres.y, spheres.z, reach);
  order(spheres.size(), [&](std::size_t s) {
    const double rs = spheres.radius[s];
    const std::uint32_t me = spheres.owner[s];
    cells.for_each_within(spheres.x[s], spheres.y[s], spheres.z[s],
                          [&](std::size_t j, double, double, double, double r2) {
                            if (spheres.owner[j] == me) return;
                            const double touch = rule.sphere_pair(rs, spheres.radius[j]);
                            if (r2 < touch * touch) visit(s, j);
                          });
  });
}

/// Partner counts of the bodies first .. last-1 (the others' stay 0; last = npos: every body):
/// distinct touching bodies o with accept(o), plus the wall faces reached when options.walls is
/// given (added to `walls_reached` too, per body, if not null). The counts of a body do not
/// depend on the range it is counted in.
template <class Accept>
std::vector<std::uint32_t> count_partners(const SphereArrays& spheres, std::size_t n_bodies,
                                          const CoordinationOptions& options, const char* who,
                                          Accept&& accept,
                                          std::vector<std::uint32_t>* walls_reached = nullptr,
                                          std::size_t first = 0,
                                          std::size_t last = static_cast<std::size_t>(-1)) {
  require_lengths(who, "SphereArrays", spheres.size(), {{"owner", spheres.owner.size()}});
  // Owners in range, each body's spheres contiguous.
  const std::vector<SphereRange> ranges = body_sphere_ranges(spheres.owner, n_bodies, who);
  last = std::min(last, n_bodies);
  first = std::min(first, last);
  // The spheres of bodies [first, last), a body's together.
  const auto order = [&](std::size_t n, auto&& f) {
    if (first == 0 && last == n_bodies) return AllSpheres{}(n, f);
    for (std::size_t b = first; b < last; ++b)
      for (std::size_t s = ranges[b].begin; s < ranges[b].end; ++s) f(s);
  };
  std::vector<std::uint32_t> count(n_bodies, 0);
  // A partner is counted once per body: stamp[o] = the body that last counted o (its spheres are
  // visited together).
  std::vector<std::uint32_t> stamp(n_bodies, std::numeric_limits<std::uint32_t>::max());
  detail::for_each_touching(
      spheres, options, who,
      [&](std::size_t s, std::size_t j) {
        const std::uint32_t me = spheres.owner[s], o = spheres.owner[j];
        if (stamp[o] == me || !accept(o)) return;
        stamp[o] = me;
        ++count[me];
      },
      order);
  if (walls_reached) walls_reached->assign(n_bodies, 0);
  if (options.walls) {
    const AxisBox& w = *options.walls;
    w.validate(std::string(who) + ": walls");
    require_lengths(who, "SphereArrays", spheres.size(),
                    {{"y", spheres.y.size()}, {"z", spheres.z.size()}});
    const TouchRule rule = touch_rule(options, who);
    std::vector<std::uint8_t> faces(n_bodies, 0);  // bit 2k: face lo of axis k, bit 2k+1: hi
    order(spheres.size(), [&](std::size_t s) {
      const double p[3] = {spheres.x[s], spheres.y[s], spheres.z[s]};
      const double reach = rule.wall(spheres.radius[s]);
      for (int k = 0; k < 3; ++k) {
        if (p[k] - w.lo[k] < reach)
          faces[spheres.owner[s]] |= static_cast<std::uint8_t>(1u << (2 * k));
        if (w.hi[k] - p[k] < reach)
          faces[spheres.owner[s]] |= static_cast<std::uint8_t>(1u << (2 * k + 1));
      }
    });
    for (std::size_t b = first; b < last; ++b) {
      const auto n = static_cast<std::uint32_t>(std::popcount(faces[b]));
      count[b] += n;
      if (walls_reached) (*walls_reached)[b] = n;
    }
  }
  return count;
}
}  // namespace detail

/// Number of distinct touching partner bodies of every body 0 .. n_bodies-1 (see the header), plus
/// the walls reached when options.walls is given. partners_in_region needs the region and the body
/// centres: use mean_coordination (refused here).
inline std::vector<std::uint32_t> coordination_numbers(const SphereArrays& spheres,
                                                       std::size_t n_bodies,
                                                       const CoordinationOptions& options = {}) {
  constexpr const char* who = "grains::analysis::coordination_numbers";
  if (options.partners_in_region)
    throw std::invalid_argument(std::string(who) +
                                ": partners_in_region needs a region and the body centres; "
                                "use mean_coordination");
  return detail::count_partners(spheres, n_bodies, options, who,
                                [](std::uint32_t) { return true; });
}

/// Number of sphere-sphere contacts: pairs of primary spheres of different bodies closer than
/// r_i + r_j + contact_offset (or contact_ratio (r_i + r_j)), each pair once (offset 0: the
/// overlapping pairs, what a DEM code calls its contacts); walls and partners_in_region are not
/// read. Reads SphereArrays x, y, z, radius and owner only (any owner order), so
/// it serves data from other codes. One linked-cell pass, O(N).
inline std::size_t sphere_contacts(const SphereArrays& spheres,
                                   const CoordinationOptions& options = {}) {
  std::size_t n = 0;
  detail::for_each_touching(spheres, options, "grains::analysis::sphere_contacts",
                            [&](std::size_t s, std::size_t j) { n += j > s; });
  return n;
}

/// Result of mean_coordination().
struct CoordinationResult {
  double mean = 0.0;                 ///< z [-]; NaN when no body centre lies in the region
  std::size_t bodies = 0;            ///< centre bodies counted [-]
  std::size_t partner_sum = 0;       ///< sum of their partner counts, walls included [-]
  std::size_t wall_partner_sum = 0;  ///< the walls among them (0 unless options.walls) [-]

  /// The result of two ranges of bodies together (mean_coordination_of): counts add exactly,
  /// so the parts of consecutive ranges, added in any order, are the whole's result.
  CoordinationResult operator+(const CoordinationResult& o) const noexcept {
    CoordinationResult r{0.0, bodies + o.bodies, partner_sum + o.partner_sum,
                         wall_partner_sum + o.wall_partner_sum};
    r.mean = r.bodies ? static_cast<double>(r.partner_sum) / static_cast<double>(r.bodies)
                      : std::numeric_limits<double>::quiet_NaN();
    return r;
  }
};

/// mean_coordination over the centre bodies among first .. last-1 alone (their partners
/// anywhere): a part of the whole's result, which the parts of consecutive ranges add up to
/// (CoordinationResult::operator+), so that z can be computed in shares (over MPI ranks) with the
/// bits of one pass.
inline CoordinationResult mean_coordination_of(const SphereArrays& spheres,
                                               const BodyArrays& bodies, const AxisBox& region,
                                               const CoordinationOptions& options,
                                               std::size_t first, std::size_t last) {
  constexpr const char* who = "grains::analysis::mean_coordination";
  region.validate(std::string(who) + ": region");
  require_lengths(who, "BodyArrays", bodies.size(),
                  {{"y", bodies.y.size()}, {"z", bodies.z.size()}});
  const auto inside = [&](std::size_t b) {
    return region.contains(bodies.x[b], bodies.y[b], bodies.z[b]);
  };
  last = std::min(last, bodies.size());
  first = std::min(first, last);
  std::vector<std::uint32_t> walls;
  const auto count = options.partners_in_region
                         ? detail::count_partners(spheres, bodies.size(), options, who, inside,
                                                  &walls, first, last)
                         : detail::count_partners(
                               spheres, bodies.size(), options, who,
                               [](std::uint32_t) { return true; }, &walls, first, last);
  CoordinationResult res;
  for (std::size_t b = first; b < last; ++b)
    if (inside(b)) {
      ++res.bodies;
      res.partner_sum += count[b];
      res.wall_partner_sum += walls[b];
    }
  return res + CoordinationResult{};  // (the mean of the sums)
}

/// Mean coordination number z over the bodies whose centre of mass lies in `region`.
inline CoordinationResult mean_coordination(const SphereArrays& spheres, const BodyArrays& bodies,
                                            const AxisBox& region,
                                            const CoordinationOptions& options = {}) {
  return mean_coordination_of(spheres, bodies, region, options, 0, bodies.size());
}

}  // namespace grains::analysis
