#pragma once
// grains::mpi::TileGrid and the cuts of a decomposition over ranks (docs/mpi.md): the scene's box
// is covered by a fixed grid of tiles numbered along the Morton (Z-order) curve, the order the
// bodies are stored in; each rank owns one contiguous range of that curve, cut where the tiles'
// measured costs split evenly, and keeps as ghosts the bodies of every other tile within the
// ghost width of its own. Whole bodies go by their centre of mass: a clump is never split.
// Pure arithmetic, without MPI: the same cuts on every rank from the same inputs, and testable in
// one process.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/state/body_order.hpp>
#include <limits>
#include <numeric>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace grains::mpi {

/// The ghost width [m]: the farthest centre-to-centre distance at which a body of another rank
/// can act on one of this rank's bodies before the next neighbour-list rebuild. Two bodies'
/// spheres touch only within the sum of their bounding radii (largest_body_reach each: the
/// farthest sphere surface from a body's centre of mass [m]), listed with the contact lists'
/// skin [m]; long-range pairs act within long_range_cutoff between centres, listed with
/// long_range_skin [m] (0 and 0 without a long-range potential).
inline double ghost_width(double largest_body_reach, double skin, double long_range_cutoff = 0.0,
                          double long_range_skin = 0.0) {
  for (const double v : {largest_body_reach, skin, long_range_cutoff, long_range_skin})
    if (!(std::isfinite(v) && v >= 0.0))
      throw std::invalid_argument(
          "grains::mpi::ghost_width: reach, skins and cut-off must be finite and >= 0 [m]");
  return std::max(2.0 * largest_body_reach + skin, long_range_cutoff + long_range_skin);
}

/// The Morton key of tile (i, j, k): the bits of i, j and k interleaved (i lowest), 21 bits each,
/// the curve the bodies are stored along (state/body_order.hpp).
inline std::uint64_t morton_key(std::uint32_t i, std::uint32_t j, std::uint32_t k) {
  return grains::detail::morton_key(i, j, k);
}

/// A fixed grid of tiles over an axis-aligned box, each tile with a position on the Morton curve.
class TileGrid {
 public:
  static constexpr std::uint32_t max_tiles_per_axis = 1u << 21;  ///< the Morton key's bits

  /// tiles[a] tiles along axis a over [lower, upper] [m]; each count in [1, 2^21], the box's
  /// extent positive and finite on every axis.
  TileGrid(const Eigen::Vector3d& lower, const Eigen::Vector3d& upper,
           std::array<std::uint32_t, 3> tiles)
      : lower_(lower), upper_(upper), tiles_(tiles) {
    for (int a = 0; a < 3; ++a) {
      if (!(std::isfinite(lower[a]) && std::isfinite(upper[a]) && upper[a] > lower[a]))
        throw std::invalid_argument(
            "grains::mpi::TileGrid: the box's upper corner must lie above "
            "its lower corner on every axis, both finite [m]");
      if (tiles[a] < 1 || tiles[a] > max_tiles_per_axis)
        throw std::invalid_argument("grains::mpi::TileGrid: the tile count along axis " +
                                    std::to_string(a) + " must be in [1, 2^21], not " +
                                    std::to_string(tiles[a]));
      edge_[a] = (upper[a] - lower[a]) / tiles[a];
    }
    const std::size_t n = count();
    std::vector<std::uint64_t> key(n);
    for (std::size_t t = 0; t < n; ++t) {
      const auto c = coordinates(t);
      key[t] = morton_key(c[0], c[1], c[2]);
    }
    curve_.resize(n);
    std::iota(curve_.begin(), curve_.end(), std::uint32_t{0});
    std::sort(curve_.begin(), curve_.end(),
              [&](std::uint32_t a, std::uint32_t b) { return key[a] < key[b]; });
    position_.resize(n);
    for (std::size_t p = 0; p < n; ++p) position_[curve_[p]] = static_cast<std::uint32_t>(p);
  }

  /// The coarsest grid over the box whose tiles are at least min_edge wide on every axis [m]
  /// (one tile along an axis shorter than that), capped at max_per_axis tiles per axis.
  static TileGrid with_edge(const Eigen::Vector3d& lower, const Eigen::Vector3d& upper,
                            double min_edge, std::uint32_t max_per_axis = 64) {
    if (!(std::isfinite(min_edge) && min_edge > 0.0))
      throw std::invalid_argument(
          "grains::mpi::TileGrid::with_edge: the tile edge must be finite "
          "and > 0 [m]");
    std::array<std::uint32_t, 3> n{};
    for (int a = 0; a < 3; ++a) {
      const double fit = std::floor((upper[a] - lower[a]) / min_edge);
      n[a] = static_cast<std::uint32_t>(std::clamp(fit, 1.0, static_cast<double>(max_per_axis)));
    }
    return TileGrid(lower, upper, n);
  }

  /// A grid whose curve is a coarsening of the bodies' stored order (state/body_order.hpp), where
  /// [lower, upper] is the bounding box of the centres that order was sorted over: 2^m tiles on
  /// every axis, each 2^(21 - m) of the order's quantisation cells wide, so that a tile's place on
  /// the curve is the top 3m bits of its bodies' keys. A rank's tiles then hold a run of the
  /// stored order (until the bodies move across tiles), and its owned bodies lie in few runs among
  /// its ghosts. m is the largest with tiles at least min_edge wide [m] and at most max_per_axis
  /// per axis; none (nullopt) where that leaves fewer than 4 tiles along an axis.
  static std::optional<TileGrid> along_body_order(const Eigen::Vector3d& lower,
                                                  const Eigen::Vector3d& upper, double min_edge,
                                                  std::uint32_t max_per_axis = 64) {
    if (!(std::isfinite(min_edge) && min_edge > 0.0))
      throw std::invalid_argument(
          "grains::mpi::TileGrid::along_body_order: the tile edge must be finite and > 0 [m]");
    constexpr double cells = 2097151.0;  // the order's 2^21 - 1 cells per axis
    int m = 21;
    for (int a = 0; a < 3; ++a) {
      const double extent = upper[a] - lower[a];
      if (!(std::isfinite(extent) && extent > 0.0)) return std::nullopt;
      int fit = 0;
      while (fit < 21 && (std::uint32_t{2} << fit) <= max_per_axis &&
             extent / static_cast<double>(std::uint32_t{2} << fit) >= min_edge)
        ++fit;
      m = std::min(m, fit);
    }
    if (m < 2) return std::nullopt;
    // The order's cell a body falls in is floor((x - lower) * cells / extent); the tile of 2^(21-m)
    // such cells reaches 2^21 / cells of the extent past lower at its top.
    const double reach = 2097152.0 / cells;
    const auto n = std::uint32_t{1} << m;
    return TileGrid(lower, lower + (upper - lower) * reach, {n, n, n});
  }

  std::size_t count() const noexcept { return std::size_t{tiles_[0]} * tiles_[1] * tiles_[2]; }
  const std::array<std::uint32_t, 3>& tiles() const noexcept { return tiles_; }
  const Eigen::Vector3d& edge() const noexcept { return edge_; }  ///< [m]
  /// Tile t's (i, j, k), t = i + n_x (j + n_y k).
  std::array<std::uint32_t, 3> coordinates(std::size_t t) const noexcept {
    return {static_cast<std::uint32_t>(t % tiles_[0]),
            static_cast<std::uint32_t>(t / tiles_[0] % tiles_[1]),
            static_cast<std::uint32_t>(t / (std::size_t{tiles_[0]} * tiles_[1]))};
  }
  /// The tile holding point x [m]: a point on a face between two tiles belongs to the upper one,
  /// a point on or beyond the box's faces to the tile at that face (bodies outside the box stay
  /// in its outer tiles).
  std::uint32_t tile_of(const Eigen::Vector3d& x) const noexcept {
    std::array<std::uint32_t, 3> c{};
    for (int a = 0; a < 3; ++a) {
      const double u = std::floor((x[a] - lower_[a]) / edge_[a]);
      c[a] = static_cast<std::uint32_t>(
          std::clamp(std::isnan(u) ? 0.0 : u, 0.0, static_cast<double>(tiles_[a] - 1)));
    }
    return c[0] + tiles_[0] * (c[1] + tiles_[1] * c[2]);
  }
  /// The tiles in curve order, and each tile's place on the curve.
  std::span<const std::uint32_t> curve() const noexcept { return curve_; }
  std::uint32_t curve_position(std::size_t t) const noexcept { return position_[t]; }

  /// The shortest distance between the boxes of tiles a and b [m] (0 for neighbours).
  double distance(std::size_t a, std::size_t b) const noexcept {
    const auto ca = coordinates(a), cb = coordinates(b);
    double d2 = 0.0;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t gap = ca[k] > cb[k] ? ca[k] - cb[k] : cb[k] - ca[k];
      const double g = gap > 0 ? (gap - 1) * edge_[k] : 0.0;
      d2 += g * g;
    }
    return std::sqrt(d2);
  }

 private:
  Eigen::Vector3d lower_, upper_;
  std::array<std::uint32_t, 3> tiles_;
  Eigen::Vector3d edge_ = Eigen::Vector3d::Zero();
  std::vector<std::uint32_t> curve_;     ///< [curve position] tile
  std::vector<std::uint32_t> position_;  ///< [tile] curve position
};

/// The cuts of the curve among `ranks` ranks: offsets[r] .. offsets[r + 1] are rank r's curve
/// positions (ranks + 1 offsets, 0 first, cost.size() last). cost[p] is the measured cost of the
/// tile at curve position p (>= 0, finite; the unit does not matter). Each cut is placed where the
/// running sum (in curve order) comes nearest to r / ranks of the total, so that no rank's cost
/// exceeds total / ranks by more than the costliest tile; with all costs zero, by tile count.
/// Ranks may own no tile (a scene smaller than the rank count). The same inputs give the same
/// cuts on every rank.
inline std::vector<std::size_t> cut_curve(std::span<const double> cost, int ranks) {
  if (ranks < 1)
    throw std::invalid_argument("grains::mpi::cut_curve: the rank count must be >= 1, not " +
                                std::to_string(ranks));
  for (const double c : cost)
    if (!(std::isfinite(c) && c >= 0.0))
      throw std::invalid_argument(
          "grains::mpi::cut_curve: every tile's cost must be finite and >= 0");
  const std::size_t n = cost.size();
  std::vector<double> prefix(n + 1, 0.0);  // running sums in curve order (fixed order)
  for (std::size_t p = 0; p < n; ++p) prefix[p + 1] = prefix[p] + cost[p];
  const double total = prefix[n];
  std::vector<std::size_t> offsets(static_cast<std::size_t>(ranks) + 1, 0);
  offsets.back() = n;
  for (int r = 1; r < ranks; ++r) {
    std::size_t at;
    if (total > 0.0) {
      const double target = total * r / ranks;
      // The first position whose running sum reaches the target, or the one before it if that
      // one is nearer.
      at = static_cast<std::size_t>(std::lower_bound(prefix.begin(), prefix.end(), target) -
                                    prefix.begin());
      if (at > 0 && target - prefix[at - 1] <= prefix[at] - target) --at;
    } else {
      at = n * static_cast<std::size_t>(r) / static_cast<std::size_t>(ranks);
    }
    offsets[static_cast<std::size_t>(r)] =
        std::clamp(at, offsets[static_cast<std::size_t>(r) - 1], n);
  }
  return offsets;
}

/// The rank owning curve position p under `offsets` (cut_curve).
inline int owner_of(std::span<const std::size_t> offsets, std::size_t p) {
  return static_cast<int>(std::upper_bound(offsets.begin(), offsets.end(), p) - offsets.begin()) -
         1;
}

/// The tiles rank r keeps as ghosts: every tile of another rank within `width` [m] of one of
/// r's own tiles (TileGrid::distance; a tile at the width itself counts, its distance's rounding
/// included, so that a body at the ghost width is never missed), ascending. The relation is
/// symmetric: a tile of rank s is among r's ghosts exactly where one of r's tiles is among s's
/// ghosts (distance is).
inline std::vector<std::uint32_t> ghost_tiles(const TileGrid& grid,
                                              std::span<const std::size_t> offsets, int r,
                                              double width) {
  if (!(std::isfinite(width) && width >= 0.0))
    throw std::invalid_argument("grains::mpi::ghost_tiles: the width must be finite and >= 0 [m]");
  const auto n = grid.tiles();
  const double within = width * (1.0 + 8.0 * std::numeric_limits<double>::epsilon());
  std::array<std::uint32_t, 3> reach{};  // tiles per axis a ghost may lie away
  for (int a = 0; a < 3; ++a)
    reach[a] = static_cast<std::uint32_t>(
        std::min<double>(n[a], std::floor(within / grid.edge()[a]) + 1.0));
  std::vector<std::uint8_t> seen(grid.count(), 0);
  std::vector<std::uint32_t> out;
  const auto lo = offsets[static_cast<std::size_t>(r)],
             hi = offsets[static_cast<std::size_t>(r) + 1];
  for (std::size_t p = lo; p < hi; ++p) {
    const std::uint32_t t = grid.curve()[p];
    const auto c = grid.coordinates(t);
    std::array<std::uint32_t, 3> from{}, to{};
    for (int a = 0; a < 3; ++a) {
      from[a] = c[a] >= reach[a] ? c[a] - reach[a] : 0;
      to[a] = std::min(n[a] - 1, c[a] + reach[a]);
    }
    for (std::uint32_t k = from[2]; k <= to[2]; ++k)
      for (std::uint32_t j = from[1]; j <= to[1]; ++j)
        for (std::uint32_t i = from[0]; i <= to[0]; ++i) {
          const std::uint32_t u = i + n[0] * (j + n[1] * k);
          const std::size_t q = grid.curve_position(u);
          if (seen[u] || (q >= lo && q < hi) || grid.distance(t, u) > within) continue;
          seen[u] = 1;
          out.push_back(u);
        }
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace grains::mpi
