#pragma once
// grains::CellBinning: points counting-sorted into a uniform grid of cubic cells, the one binning
// behind the neighbour lists (grains::CellList, neighbor/cell_list.hpp) and the pair queries of
// the analysis functors (grains::analysis::CellList, analysis/cell_list.hpp).
//
// Cell (ix, iy, iz) has index ix + nx (iy + ny iz); the points are stably counting-sorted by cell
// (inside a cell they keep ascending input index) and their coordinates copied in that order, so
// the cells ix-k..ix+k of one (iy, iz) row are one contiguous range of sorted slots. The grid
// covers the bounding box of the points; when the requested edge would give more than
// max(125, cells_per_point n) cells the edge is enlarged (still correct for any query up to the
// requested edge, only more candidates), so memory stays O(n) for sparse or spread-out points.
// All buffers are members and only grow: rebinning allocates nothing once sizes have settled.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/core/aligned_vector.hpp>
#include <stdexcept>
#include <string>

namespace grains {

class CellBinning {
 public:
  /// Bounding box [lo, hi] of n ≥ 1 points [m]; a non-finite coordinate is refused, naming `who`.
  static void bounds(const double* x, const double* y, const double* z, std::size_t n, double lo[3],
                     double hi[3], const char* who) {
    lo[0] = hi[0] = x[0];
    lo[1] = hi[1] = y[0];
    lo[2] = hi[2] = z[0];
    // v - v is 0 for finite v and NaN otherwise; one sum finds any non-finite coordinate.
    double nonfinite = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      lo[0] = std::min(lo[0], x[i]);
      hi[0] = std::max(hi[0], x[i]);
      lo[1] = std::min(lo[1], y[i]);
      hi[1] = std::max(hi[1], y[i]);
      lo[2] = std::min(lo[2], z[i]);
      hi[2] = std::max(hi[2], z[i]);
      nonfinite += (x[i] - x[i]) + (y[i] - y[i]) + (z[i] - z[i]);
    }
    if (!(nonfinite == 0.0))
      throw std::invalid_argument(std::string(who) +
                                  ": a position is not finite (NaN or infinite); the state has "
                                  "diverged, check the time step and the input");
  }

  /// Bins n ≥ 1 points lying in [lo, hi] into cells of edge ≥ h [m] (h > 0 and finite).
  void bin(const double* x, const double* y, const double* z, std::size_t n, const double lo[3],
           const double hi[3], double h, double cells_per_point) {
    const double limit = std::max(125.0, cells_per_point * static_cast<double>(n));
    for (;;) {
      double total = 1.0;
      for (int d = 0; d < 3; ++d) total *= std::floor((hi[d] - lo[d]) / h) + 1.0;
      if (total <= limit) break;
      h *= std::max(1.01, std::cbrt(total / limit));
    }
    edge_ = h;
    inv_h_ = 1.0 / h;
    for (int d = 0; d < 3; ++d) {
      lo_[d] = lo[d];
      dims_[d] = static_cast<std::size_t>(std::floor((hi[d] - lo[d]) / h)) + 1;
    }
    const std::size_t ncell = dims_[0] * dims_[1] * dims_[2];
    cell_of_.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      cell_of_[i] = static_cast<std::uint32_t>(
          coord(x[i], 0) + dims_[0] * (coord(y[i], 1) + dims_[1] * coord(z[i], 2)));
    cell_start_.assign(ncell + 1, 0);
    for (std::size_t i = 0; i < n; ++i) ++cell_start_[cell_of_[i] + 1];
    for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
    fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
    order_.resize(n);
    sx_.resize(n);
    sy_.resize(n);
    sz_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t q = fill_[cell_of_[i]]++;
      order_[q] = static_cast<std::uint32_t>(i);
      sx_[q] = x[i];
      sy_[q] = y[i];
      sz_[q] = z[i];
    }
  }

  /// Cell coordinate along axis d of a binned point (inside the box).
  std::size_t coord(double v, int d) const noexcept {
    const auto c = static_cast<std::size_t>((v - lo_[d]) * inv_h_);
    return c < dims_[d] ? c : dims_[d] - 1;
  }
  /// Cell coordinate along axis d of any point, clamped to the grid (NaN gives 0).
  std::size_t clamped_coord(double v, int d) const noexcept {
    const double c = std::floor((v - lo_[d]) * inv_h_);
    if (!(c >= 0.0)) return 0;
    return c < static_cast<double>(dims_[d]) ? static_cast<std::size_t>(c) : dims_[d] - 1;
  }

  double edge() const noexcept { return edge_; }  ///< [m]
  std::size_t dims(int d) const noexcept { return dims_[d]; }
  std::size_t cell_count() const noexcept {
    return cell_start_.empty() ? 0 : cell_start_.size() - 1;
  }
  /// First sorted slot of cell c; cell_start(ncell) = n.
  std::uint32_t cell_start(std::size_t c) const noexcept { return cell_start_[c]; }
  std::uint32_t order(std::size_t q) const noexcept {
    return order_[q];
  }  ///< input index of slot q
  const std::uint32_t* order_data() const noexcept { return order_.data(); }
  const double* sx() const noexcept { return sx_.data(); }  ///< coordinates in slot order [m]
  const double* sy() const noexcept { return sy_.data(); }
  const double* sz() const noexcept { return sz_.data(); }

 private:
  double edge_ = 0.0;
  double inv_h_ = 0.0;
  double lo_[3] = {0.0, 0.0, 0.0};
  std::size_t dims_[3] = {1, 1, 1};
  AlignedVector<std::uint32_t> cell_of_;     ///< cell of each point, input order
  AlignedVector<std::uint32_t> cell_start_;  ///< size ncell + 1
  AlignedVector<std::uint32_t> fill_;
  AlignedVector<std::uint32_t> order_;
  AlignedVector<double> sx_, sy_, sz_;
};

}  // namespace grains
