#pragma once
// grains::CellList: the linked-cell engine behind every neighbour list of grains.
//
// Given n points (x, y, z) with a radius r_i and an optional group id g_i, it lists every pair
// i < j with g_i != g_j and |x_i - x_j| < r_i + r_j + margin, sorted by (i, j). Used twice:
//  - primary spheres: r_i = sphere radius, g_i = owning body, margin = extra gap + Verlet skin;
//  - body centres of mass (long-range potential): r_i = cut-off / 2, no groups, margin = skin.
//
// Method: cubic cells of edge h >= (2 max r + margin) / k, k the subdivision (2 max r + margin is
// the longest pair distance that can qualify), so every partner of a point lies within k cells
// along each axis. The points are binned by grains::CellBinning (core/cell_binning.hpp: counting
// sort by cell, coordinates copied in that order), so the cells ix-k..ix+k of one (iy, iz) row are
// one contiguous range: (2k+1)^2 unit-stride scans per point (9 for k = 1) instead of (2k+1)^3
// scattered ones. The box is the bounding box of the current points (no fixed domain); when it is
// so large or so sparse that there would be more than max_cells_per_point k^3 cells per point, h
// is enlarged (still correct, only more candidates).
// All buffers are members and only grow, so a rebuild allocates nothing once sizes have settled.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/concepts/neighbor_search.hpp>
#include <grains/core/aligned_vector.hpp>
#include <grains/core/cell_binning.hpp>
#include <grains/core/parallel.hpp>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace grains {

/// A read-only view of a point set for CellList::build (structure of arrays, n entries each).
struct PointSet {
  const double* x = nullptr;  ///< [m]
  const double* y = nullptr;  ///< [m]
  const double* z = nullptr;  ///< [m]
  const double* radius =
      nullptr;  ///< per-point reach r_i [m]; nullptr: every point has uniform_radius
  double uniform_radius = 0.0;           ///< [m], used when radius == nullptr
  const std::uint32_t* group = nullptr;  ///< pairs within one group are skipped; nullptr: no groups
  std::size_t n = 0;
};

class CellList {
 public:
  /// Upper bound on cells per point (times subdivision^3): keeps memory O(n) for dilute or
  /// spread-out configurations.
  static constexpr double max_cells_per_point = 2.0;

  /// subdivision k: cells of edge h/k scanned ±k cells around each point. k = 2 scans
  /// 125/8 = 15.6 h^3 instead of 27 h^3 but runs 25 row ranges instead of 9.
  explicit CellList(int subdivision = 1) : subdivision_(subdivision) {
    if (subdivision < 1 || subdivision > 4)
      throw std::invalid_argument("grains::CellList: subdivision must be 1 to 4, got " +
                                  std::to_string(subdivision));
  }
  int subdivision() const noexcept { return subdivision_; }

  /// Lists every pair i < j of different groups with |x_i - x_j| < r_i + r_j + margin into `out`
  /// (cleared first), sorted by (i, j). `who` names the caller in error messages. The scan runs
  /// on up to `threads` threads in pieces of `piece` points whose lists are joined in piece order,
  /// so the list is the same for any thread count.
  void build(const PointSet& p, double margin, std::vector<IndexPair>& out, const char* who,
             int threads = 1) {
    out.clear();
    const std::size_t n = p.n;
    if (n > std::numeric_limits<std::uint32_t>::max())
      throw std::invalid_argument(std::string(who) + ": more than 2^32 - 1 points");
    if (!(margin >= 0.0) || !std::isfinite(margin))
      throw std::invalid_argument(std::string(who) +
                                  ": margin (extra gap + skin) must be finite "
                                  "and >= 0, got " +
                                  std::to_string(margin));
    if (n < 2) return;

    double lo[3], hi[3];
    CellBinning::bounds(p.x, p.y, p.z, n, lo, hi, who);
    const double rmax = max_reach(p, who);
    const double reach_max = 2.0 * rmax + margin;
    if (!(reach_max > 0.0)) return;  // zero reach: |d| < 0 never holds
    const std::size_t k = static_cast<std::size_t>(subdivision_);
    // Cell edge h ≥ reach_max / k, so every partner lies within k cells along each axis.
    grid_.bin(p.x, p.y, p.z, n, lo, hi, reach_max / static_cast<double>(k),
              max_cells_per_point * static_cast<double>(k * k * k));
    const std::size_t nx = grid_.dims(0), ny = grid_.dims(1), nz = grid_.dims(2);
    const double* const sx = grid_.sx();
    const double* const sy = grid_.sy();
    const double* const sz = grid_.sz();
    const std::uint32_t* const order = grid_.order_data();
    sr_.resize(n);
    sg_.resize(n);
    for (std::size_t q = 0; q < n; ++q) {
      const std::uint32_t i = order[q];
      sr_[q] = p.radius ? p.radius[i] : p.uniform_radius;
      sg_[q] = p.group ? p.group[i] : i;
    }
    const std::size_t pieces = (n + piece - 1) / piece;
    const int team = parallel::team_for(threads, pieces, 1);
    local_.resize(static_cast<std::size_t>(team));
    for (auto& l : local_) l.resize(n);  // at most n - 1 partners per point
    piece_pairs_.resize(std::max(piece_pairs_.size(), pieces));

    // Scan in index order so that the output is sorted by i; the j found for one i come from up to
    // nine rows and are sorted in a small local buffer (a few tens of entries).
    parallel::for_each_index(team, pieces, 1, [&](std::size_t pc, int thread) {
      std::vector<IndexPair>& piece_out = piece_pairs_[pc];
      piece_out.clear();
      for (std::size_t i = pc * piece; i < std::min(n, (pc + 1) * piece); ++i) {
        const std::size_t ix = grid_.coord(p.x[i], 0);
        const std::size_t iy = grid_.coord(p.y[i], 1);
        const std::size_t iz = grid_.coord(p.z[i], 2);
        const std::size_t x0 = ix > k ? ix - k : 0, x1 = std::min(ix + k, nx - 1);
        const std::size_t y0 = iy > k ? iy - k : 0, y1 = std::min(iy + k, ny - 1);
        const std::size_t z0 = iz > k ? iz - k : 0, z1 = std::min(iz + k, nz - 1);
        const double xi = p.x[i], yi = p.y[i], zi = p.z[i];
        const double ri = (p.radius ? p.radius[i] : p.uniform_radius) + margin;
        const std::uint32_t gi = p.group ? p.group[i] : static_cast<std::uint32_t>(i);
        const auto ui = static_cast<std::uint32_t>(i);
        std::uint32_t* const found = local_[static_cast<std::size_t>(thread)].data();
        std::size_t nfound = 0;
        for (std::size_t cz = z0; cz <= z1; ++cz)
          for (std::size_t cy = y0; cy <= y1; ++cy) {
            const std::size_t row = nx * (cy + ny * cz);
            const std::uint32_t q0 = grid_.cell_start(row + x0),
                                q1 = grid_.cell_start(row + x1 + 1);
            for (std::uint32_t q = q0; q < q1; ++q) {
              const double dx = sx[q] - xi, dy = sy[q] - yi, dz = sz[q] - zi;
              const double reach = ri + sr_[q];
              // Branch-free append: the slot is written always and kept only if the pair qualifies.
              found[nfound] = order[q];
              nfound +=
                  (order[q] > ui) & (sg_[q] != gi) & (dx * dx + dy * dy + dz * dz < reach * reach);
            }
          }
        if (nfound > 1) std::sort(found, found + nfound);
        for (std::size_t t = 0; t < nfound; ++t) piece_out.push_back(IndexPair{ui, found[t]});
      }
    });
    std::size_t total = 0;
    for (std::size_t pc = 0; pc < pieces; ++pc) total += piece_pairs_[pc].size();
    out.reserve(total);
    for (std::size_t pc = 0; pc < pieces; ++pc)
      out.insert(out.end(), piece_pairs_[pc].begin(), piece_pairs_[pc].end());
  }
  /// Points per piece of the threaded scan.
  static constexpr std::size_t piece = 2048;

  /// Cells of the last build (for diagnostics and tests).
  std::size_t cell_count() const noexcept { return grid_.cell_count(); }

 private:
  /// Largest per-point reach r_i [m]; a negative or non-finite one is refused.
  static double max_reach(const PointSet& p, const char* who) {
    double rmax = p.uniform_radius;
    if (p.radius) {
      rmax = 0.0;
      double bad = 0.0;
      for (std::size_t i = 0; i < p.n; ++i) {
        rmax = std::max(rmax, p.radius[i]);
        bad += (p.radius[i] < 0.0 ? 1.0 : 0.0) + (p.radius[i] - p.radius[i]);
      }
      if (!(bad == 0.0))
        throw std::invalid_argument(std::string(who) + ": a radius is negative or not finite");
    } else if (!(rmax >= 0.0) || !std::isfinite(rmax)) {
      throw std::invalid_argument(std::string(who) + ": the reach must be finite and >= 0");
    }
    return rmax;
  }

  CellBinning grid_;
  AlignedVector<double> sr_;                         ///< reach in cell order
  AlignedVector<std::uint32_t> sg_;                  ///< group in cell order
  std::vector<AlignedVector<std::uint32_t>> local_;  ///< [thread] partners of one point
  std::vector<std::vector<IndexPair>> piece_pairs_;  ///< [piece] its pairs, before the join
  int subdivision_ = 1;
};

}  // namespace grains
