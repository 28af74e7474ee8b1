#pragma once
// grains::analysis::RadiusQuery: a fixed-radius query over a point set for the analysis functors —
// every stored point within a cut-off of a given point, over the 27 cells around it. O(N)
// construction (grains::CellBinning, the binning the neighbour lists use, with cells of edge at
// least the cut-off), so every pair analysis (coordination, g(r), bond orientation) costs O(N) for
// a bounded density. Coordinates are binned in cell order, so a query walks contiguous memory.
// Unlike grains::CellList (neighbor/cell_list.hpp), which lists the pairs of a point set with
// per-point reaches and groups for the contact and long-range lists, it stores no pairs and
// answers a query from any point.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/core/cell_binning.hpp>
#include <grains/core/message_number.hpp>
#include <span>
#include <stdexcept>
#include <string>

namespace grains::analysis {

/// Uniform grid over a set of points, cell edge >= the cut-off it was built for.
class RadiusQuery {
 public:
  /// Builds the grid over points (x[i], y[i], z[i]) [m] for queries up to `cutoff` [m] (> 0).
  /// The cell count is capped at max(125, 2 N) by enlarging the cells, so sparse or spread-out
  /// data cannot exhaust memory; larger cells cost time, never correctness.
  RadiusQuery(std::span<const double> x, std::span<const double> y, std::span<const double> z,
              double cutoff) {
    constexpr const char* who = "grains::analysis::RadiusQuery";
    if (x.size() != y.size() || x.size() != z.size())
      throw std::invalid_argument(std::string(who) + ": x, y, z have sizes " +
                                  std::to_string(x.size()) + ", " + std::to_string(y.size()) +
                                  ", " + std::to_string(z.size()) +
                                  "; pass arrays of equal length");
    if (!(std::isfinite(cutoff) && cutoff > 0.0))
      throw std::invalid_argument(std::string(who) + ": cutoff = " + message_number(cutoff) +
                                  " m; it must be finite and > 0");
    cutoff_ = cutoff;
    n_ = x.size();
    if (n_ == 0) return;
    double lo[3], hi[3];
    CellBinning::bounds(x.data(), y.data(), z.data(), n_, lo, hi, who);
    grid_.bin(x.data(), y.data(), z.data(), n_, lo, hi, cutoff, 2.0);
  }

  double cutoff() const noexcept { return cutoff_; }
  std::size_t size() const noexcept { return n_; }

  /// Calls f(j, dx, dy, dz, r2) for every stored point j with r2 = |p_j - p|^2 < cutoff^2
  /// (d = p_j - p, [m]); the caller skips j == itself where p is a stored point.
  template <class F>
  void for_each_within(double px, double py, double pz, F&& f) const {
    if (n_ == 0) return;
    const double rc2 = cutoff_ * cutoff_;
    const std::size_t nx = grid_.dims(0), ny = grid_.dims(1), nz = grid_.dims(2);
    const std::size_t cx = grid_.clamped_coord(px, 0), cy = grid_.clamped_coord(py, 1),
                      cz = grid_.clamped_coord(pz, 2);
    const std::size_t x0 = cx > 0 ? cx - 1 : 0, x1 = std::min(cx + 1, nx - 1);
    const double* const sx = grid_.sx();
    const double* const sy = grid_.sy();
    const double* const sz = grid_.sz();
    for (std::size_t k = cz > 0 ? cz - 1 : 0; k <= std::min(cz + 1, nz - 1); ++k)
      for (std::size_t j = cy > 0 ? cy - 1 : 0; j <= std::min(cy + 1, ny - 1); ++j) {
        const std::size_t row = (k * ny + j) * nx;
        const std::size_t e = grid_.cell_start(row + x1 + 1);
        for (std::size_t s = grid_.cell_start(row + x0); s < e; ++s) {
          const double dx = sx[s] - px, dy = sy[s] - py, dz = sz[s] - pz;
          const double r2 = dx * dx + dy * dy + dz * dz;
          if (r2 < rc2) f(static_cast<std::size_t>(grid_.order(s)), dx, dy, dz, r2);
        }
      }
  }

 private:
  double cutoff_ = 0.0;
  std::size_t n_ = 0;
  CellBinning grid_;
};

}  // namespace grains::analysis
