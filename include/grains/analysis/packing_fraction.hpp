#pragma once
// Packing fraction φ = V_solid / V_box inside a virtual box (Ferraz, "Random packing dynamics of
// Σ2v(2π/3)-triplets", Sec. 3: walls at least 0.30 µm inside the real walls, top at the mean
// height of the top layer). V_solid = sum over bodies of vol(union of the body's primary spheres ∩
// box), counted exactly (analysis/sphere_box_volume.hpp):
//   vol(U_b ∩ box) = sum_i vol(B_i ∩ box) - sum_{i<j} vol(B_i ∩ B_j ∩ box),
// which is exact when no point lies in three spheres of one body (checked: three pairwise
// overlapping spheres are refused). Overlaps between DIFFERENT bodies (contact deformation,
// overlap/radius ~1e-3) are counted twice, as in every DEM packing fraction: they are a property
// of the soft-sphere model, not of the packing.
//
// Virtual box (documented in docs/analysis.md):
//   x, y: [container.lo + wall_inset, container.hi - wall_inset];
//   z bottom: container.lo.z + wall_inset;
//   z top: top_height if given, else the mean height of the top layer: the xy-rectangle above is
//     tiled by square columns of edge column_width (default: one body diameter, 2 x the largest
//     bounding radius max_s |x_s - x_com| + r_s); in each column holding at least one body centre
//     of mass the highest centre of mass is that column's top-layer body; the top is the mean of
//     those heights minus top_inset (default 0).
//
// Whole-bodies φ (the same box, from the same call): phi_whole_bodies = sum over the bodies whose
// centre of mass lies in the box of the body's own union volume / V_box, a centre on a face
// counting 1/2 (on an edge 1/4, at a corner 1/8: the weight that makes counts add up over boxes
// sharing a face; "on" within face_tolerance of the box's edge, for rounding). It is the count that
// reproduces the paper's initial φ (docs/analysis.md): on the initial lattice the box top passes
// through the top layer's centres, which then count half.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <grains/analysis/array_lengths.hpp>
#include <grains/analysis/body_ranges.hpp>
#include <grains/analysis/region.hpp>
#include <grains/analysis/sphere_box_volume.hpp>
#include <grains/core/message_number.hpp>
#include <grains/state/body_arrays.hpp>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace grains::analysis {

/// Options of packing_fraction(); fill with designated initialisers.
struct PackingFractionOptions {
  double wall_inset = 0.30e-6;  ///< virtual walls this far inside the container's [m] (>= 0)
  double top_inset = 0.0;       ///< top moved this far below the top-layer mean [m] (>= 0)
  std::optional<double> top_height =
      std::nullopt;           ///< explicit top of the virtual box [m]; replaces the top layer
  double column_width = 0.0;  ///< top-layer column edge [m]; 0: one body diameter
  /// Straddling lenses are bracketed to this fraction of their volume [-] (> 0). The default bounds
  /// φ to ~5e-7 in a bed of 3000 triplets (~1000 cut lenses); each factor 10 tighter costs ~3x
  /// the slices (bench/bench_analysis.cpp, docs/analysis.md).
  double lens_relative_tolerance = 1e-3;
  /// Whole-bodies count: a centre within this fraction of the box's edge [-] (>= 0) of a face plane
  /// counts as on it. Centres rebuilt from sphere positions (analysis/external_packing.hpp) and the
  /// top-layer mean carry rounding of ~1e-15 of the box; a random packing has no centre this close.
  double face_tolerance = 1e-12;
};

/// Result of packing_fraction().
struct PackingFractionResult {
  double phi = 0.0;                       ///< packing fraction [-]
  double phi_error_bound = 0.0;           ///< guaranteed |phi - exact| bound (rounding aside) [-]
  double solid_volume = 0.0;              ///< [m^3]
  double solid_volume_error_bound = 0.0;  ///< [m^3]
  AxisBox region;                         ///< the virtual box used [m]
  double top_layer_height =
      std::numeric_limits<double>::quiet_NaN();  ///< mean top-layer COM height [m] (NaN if
                                                 ///< top_height given)
  std::size_t top_layer_columns = 0;             ///< columns that held a body [-]
  std::size_t straddling_lenses = 0;  ///< lenses cut by a box face (bracketed, not closed form) [-]
  /// Whole-bodies φ: the union volume of the bodies whose centre of mass lies in the box (weighted
  /// as `whole_bodies`) / V_box [-].
  double phi_whole_bodies = 0.0;
  double whole_bodies =
      0.0;  ///< bodies counted: centre inside 1, on a face 1/2, edge 1/4, corner 1/8 [-]
  double whole_body_volume = 0.0;  ///< sum of the counted bodies' union volumes, so weighted [m^3]
};

/// Mean centre-of-mass height [m] of the top layer over the xy-rectangle [lo, hi] (x, y of `area`;
/// z ignored) with square columns of edge `column_width` [m] (> 0): in each column the highest
/// body centre of mass counts once. Returns {height, number of non-empty columns}; height is NaN
/// when no centre lies in the rectangle.
inline std::pair<double, std::size_t> top_layer_height(const BodyArrays& bodies,
                                                       const AxisBox& area, double column_width) {
  if (!(std::isfinite(column_width) && column_width > 0.0))
    throw std::invalid_argument("grains::analysis::top_layer_height: column_width = " +
                                message_number(column_width) + " m; it must be finite and > 0");
  require_lengths("grains::analysis::top_layer_height", "BodyArrays", bodies.size(),
                  {{"y", bodies.y.size()}, {"z", bodies.z.size()}});
  const double wx = area.hi.x() - area.lo.x(), wy = area.hi.y() - area.lo.y();
  // The grid of columns is dense: refuse one that could not be held (an area far larger than the
  // packing, e.g. walls in the wrong unit) before converting its size (was: an overflowing size_t).
  const double cx = std::max(1.0, std::ceil(wx / column_width)),
               cy = std::max(1.0, std::ceil(wy / column_width));
  if (!(cx * cy <= 1e8))
    throw std::invalid_argument("grains::analysis::top_layer_height: an area of " +
                                message_number(wx) + " m x " + message_number(wy) + " m holds " +
                                message_number(cx * cy) + " columns of " +
                                message_number(column_width) +
                                " m (at most 1e8): are the walls those of the "
                                "packing, in metres?");
  const auto nx = static_cast<std::size_t>(cx), ny = static_cast<std::size_t>(cy);
  std::vector<double> top(nx * ny, -std::numeric_limits<double>::infinity());
  for (std::size_t b = 0; b < bodies.size(); ++b) {
    const double x = bodies.x[b], y = bodies.y[b];
    if (!(x >= area.lo.x() && x <= area.hi.x() && y >= area.lo.y() && y <= area.hi.y())) continue;
    const std::size_t ix =
        std::min(nx - 1, static_cast<std::size_t>((x - area.lo.x()) / column_width));
    const std::size_t iy =
        std::min(ny - 1, static_cast<std::size_t>((y - area.lo.y()) / column_width));
    top[iy * nx + ix] = std::max(top[iy * nx + ix], bodies.z[b]);
  }
  // The plain mean (its rounding is part of the exact phi's definition: results stay bit for bit
  // as they were); a lattice layer's centres then lie within an ulp of the top face, which the
  // whole-bodies count's face tolerance takes as on it.
  double sum = 0.0;
  std::size_t used = 0;
  for (const double t : top)
    if (std::isfinite(t)) {
      sum += t;
      ++used;
    }
  return {used ? sum / static_cast<double>(used) : std::numeric_limits<double>::quiet_NaN(), used};
}

namespace detail {
/// visit(i, j) for every overlapping pair i < j of the spheres in `range` (one body), after
/// refusing three pairwise overlapping spheres (the pairwise union formula would not be exact).
template <class Visit>
void for_each_body_lens(const SphereArrays& spheres, SphereRange range, Visit&& visit) {
  const auto overlap = [&](std::size_t i, std::size_t j) {
    const double r = spheres.radius[i] + spheres.radius[j];
    return (spheres.position(i) - spheres.position(j)).squaredNorm() < r * r;
  };
  for (std::size_t i = range.begin; i < range.end; ++i)
    for (std::size_t j = i + 1; j < range.end; ++j) {
      if (!overlap(i, j)) continue;
      for (std::size_t l = j + 1; l < range.end; ++l)
        if (overlap(i, l) && overlap(j, l))
          throw std::invalid_argument(
              "grains::analysis::packing_fraction: spheres " + std::to_string(i) + ", " +
              std::to_string(j) + ", " + std::to_string(l) + " of body " +
              std::to_string(spheres.owner[i]) +
              " overlap pairwise; the exact union volume here supports pairwise overlaps only "
              "(no point inside three spheres of one body)");
      visit(i, j);
    }
}
}  // namespace detail

/// Volume [m^3] of body b's union of primary spheres, exact (closed forms: balls minus lenses;
/// the same union as body_box_volume's, so equal to the body's mass / density from its exact mass
/// properties). Throws std::invalid_argument when three spheres of the body overlap pairwise.
inline double body_volume(const SphereArrays& spheres, SphereRange range) {
  double v = 0.0;
  for (std::size_t i = range.begin; i < range.end; ++i)
    v += detail::sbv::ball_volume(spheres.radius[i]);
  detail::for_each_body_lens(spheres, range, [&](std::size_t i, std::size_t j) {
    v -=
        lens_volume(spheres.position(i), spheres.radius[i], spheres.position(j), spheres.radius[j]);
  });
  return std::max(v, 0.0);
}

/// Weight of a point for whole-body counts in `box` [-]: the product over the axes of 1 strictly
/// inside, 1/2 on a face plane (within face_tolerance x the box's edge on that axis), 0 outside (so
/// a face 1/2, an edge 1/4, a corner 1/8).
inline double centre_weight(const AxisBox& box, double x, double y, double z,
                            double face_tolerance) noexcept {
  const double p[3] = {x, y, z};
  double w = 1.0;
  for (int k = 0; k < 3; ++k) {
    const double tol = face_tolerance * (box.hi[k] - box.lo[k]);
    if (!(p[k] >= box.lo[k] - tol && p[k] <= box.hi[k] + tol)) return 0.0;
    if (p[k] <= box.lo[k] + tol || p[k] >= box.hi[k] - tol) w *= 0.5;
  }
  return w;
}

/// Solid volume [m^3] of body b's union of primary spheres inside `box`, exact where no lens of
/// the body straddles a box face, else with a guaranteed error bound. Throws std::invalid_argument
/// when three spheres of the body overlap pairwise (the pairwise formula would not be exact).
inline BoundedVolume body_box_volume(const SphereArrays& spheres, SphereRange range,
                                     const AxisBox& box, double lens_relative_tolerance,
                                     std::vector<double>& scratch,
                                     std::size_t* straddling = nullptr) {
  BoundedVolume v;
  for (std::size_t i = range.begin; i < range.end; ++i)
    v.value += sphere_box_volume(spheres.position(i), spheres.radius[i], box);
  detail::for_each_body_lens(spheres, range, [&](std::size_t i, std::size_t j) {
    const BoundedVolume lens =
        lens_box_volume(spheres.position(i), spheres.radius[i], spheres.position(j),
                        spheres.radius[j], box, lens_relative_tolerance, scratch);
    if (straddling && lens.error_bound > 0.0) ++*straddling;
    v.value -= lens.value;
    v.error_bound += lens.error_bound;
  });
  v.value = std::max(v.value, 0.0);
  return v;
}

/// One body's part of packing_fraction(): its solid volume inside the virtual box and its bound
/// (body_box_volume), and how many of its lenses straddle a face.
struct BodyBoxVolume {
  double value = 0.0;          ///< [m^3]
  double error_bound = 0.0;    ///< [m^3]
  std::size_t straddling = 0;  ///< lenses cut by a box face [-]
};

/// How packing_fraction() computes the bodies' volumes: `map(n, volume)` returns volume(b) for
/// b = 0 .. n-1 in body order, as std::vector<BodyBoxVolume>, calling volume from one thread at a
/// time. InOrder calls it for each body in order. A caller may instead compute shares elsewhere
/// (on MPI ranks, each holding the whole scene) and return them gathered: packing_fraction sums
/// them in body order after the map, so φ's bits do not depend on the split.
struct InOrder {
  template <class Volume>
  std::vector<BodyBoxVolume> operator()(std::size_t n, Volume&& volume) const {
    std::vector<BodyBoxVolume> out(n);
    for (std::size_t b = 0; b < n; ++b) out[b] = volume(b);
    return out;
  }
};

/// Packing fraction inside the virtual box built from `container` (the real walls) and `options`
/// (see the header comment), the bodies' volumes computed through `map` (InOrder). O(N) in
/// spheres.
template <class Map = InOrder>
PackingFractionResult packing_fraction(const SphereArrays& spheres, const BodyArrays& bodies,
                                       const AxisBox& container,
                                       const PackingFractionOptions& options = {}, Map&& map = {}) {
  constexpr const char* who = "grains::analysis::packing_fraction";
  container.validate(std::string(who) + ": container");
  const auto non_negative = [&](const char* name, double v) {
    if (!(std::isfinite(v) && v >= 0.0))
      throw std::invalid_argument(std::string(who) + ": " + name + " = " + message_number(v) +
                                  " m; it must be finite and >= 0");
  };
  non_negative("wall_inset", options.wall_inset);
  non_negative("top_inset", options.top_inset);
  non_negative("column_width", options.column_width);
  if (!(std::isfinite(options.face_tolerance) && options.face_tolerance >= 0.0 &&
        options.face_tolerance < 0.5))
    throw std::invalid_argument(std::string(who) +
                                ": face_tolerance = " + message_number(options.face_tolerance) +
                                "; it must be finite and in [0, 0.5)");
  if (!(std::isfinite(options.lens_relative_tolerance) && options.lens_relative_tolerance > 0.0))
    throw std::invalid_argument(std::string(who) + ": lens_relative_tolerance = " +
                                message_number(options.lens_relative_tolerance) +
                                "; it must be finite and > 0");
  require_lengths(who, "SphereArrays", spheres.size(),
                  {{"y", spheres.y.size()},
                   {"z", spheres.z.size()},
                   {"radius", spheres.radius.size()},
                   {"owner", spheres.owner.size()}});
  require_lengths(who, "BodyArrays", bodies.size(),
                  {{"y", bodies.y.size()}, {"z", bodies.z.size()}});
  const auto ranges = body_sphere_ranges(spheres.owner, bodies.size(), who);

  PackingFractionResult res;
  AxisBox box = container.shrunk(options.wall_inset);
  box.validate(std::string(who) + ": container shrunk by wall_inset");
  if (options.top_height) {
    box.hi.z() = *options.top_height;
  } else {
    double width = options.column_width;
    if (width == 0.0) {
      double bound = 0.0;
      for (std::size_t b = 0; b < ranges.size(); ++b)
        for (std::size_t s = ranges[b].begin; s < ranges[b].end; ++s)
          bound = std::max(bound,
                           (spheres.position(s) - bodies.position(b)).norm() + spheres.radius[s]);
      width = 2.0 * bound;
    }
    if (!(width > 0.0))
      throw std::invalid_argument(
          std::string(who) +
          ": no sphere to size the top-layer columns; pass column_width or top_height");
    const auto [height, columns] = top_layer_height(bodies, box, width);
    if (columns == 0)
      throw std::invalid_argument(
          std::string(who) +
          ": no body centre lies inside the virtual walls, so the top layer "
          "is undefined; pass top_height or a smaller wall_inset");
    res.top_layer_height = height;
    res.top_layer_columns = columns;
    box.hi.z() = height - options.top_inset;
  }
  box.validate(std::string(who) +
               ": virtual box (container shrunk by wall_inset, top at the top layer)");
  res.region = box;

  std::vector<double> scratch;
  const std::vector<BodyBoxVolume> volumes = map(ranges.size(), [&](std::size_t b) {
    BodyBoxVolume out;
    const BoundedVolume v = body_box_volume(
        spheres, ranges[b], box, options.lens_relative_tolerance, scratch, &out.straddling);
    out.value = v.value;
    out.error_bound = v.error_bound;
    return out;
  });
  if (volumes.size() != ranges.size())
    throw std::logic_error(std::string(who) + ": the map returned " +
                           std::to_string(volumes.size()) + " volumes for " +
                           std::to_string(ranges.size()) + " bodies");
  for (std::size_t b = 0; b < ranges.size(); ++b) {
    const BodyBoxVolume& v = volumes[b];
    res.straddling_lenses += v.straddling;
    res.solid_volume += v.value;
    res.solid_volume_error_bound += v.error_bound;
    const double w =
        centre_weight(box, bodies.x[b], bodies.y[b], bodies.z[b], options.face_tolerance);
    if (w > 0.0) {
      res.whole_bodies += w;
      res.whole_body_volume += w * body_volume(spheres, ranges[b]);
    }
  }
  const double vbox = box.volume();
  res.phi = res.solid_volume / vbox;
  res.phi_error_bound = res.solid_volume_error_bound / vbox;
  res.phi_whole_bodies = res.whole_body_volume / vbox;
  return res;
}

}  // namespace grains::analysis
