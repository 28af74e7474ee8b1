// grains::mpi's decomposition arithmetic (grains/mpi/decomposition.hpp), without MPI: the Morton
// numbering of the tiles against the bit-interleaving definition, points on tile faces, the cuts'
// balance bound and determinism, and the ghost tiles against a brute-force search over every pair
// of tiles.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <grains/mpi/decomposition.hpp>
#include <numeric>
#include <random>
#include <set>
#include <stdexcept>
#include <vector>

#include "grains_test.hpp"

namespace file_test_decomposition {

using namespace grains::mpi;

namespace {
/// The Morton key by its definition: bit b of i, j, k at bits 3b, 3b + 1, 3b + 2.
std::uint64_t interleave(std::uint32_t i, std::uint32_t j, std::uint32_t k) {
  std::uint64_t key = 0;
  for (int b = 0; b < 21; ++b)
    key |= (std::uint64_t{i >> b & 1u} << (3 * b)) | (std::uint64_t{j >> b & 1u} << (3 * b + 1)) |
           (std::uint64_t{k >> b & 1u} << (3 * b + 2));
  return key;
}
}  // namespace

TEST_CASE("morton_key interleaves the bits of the tile coordinates", "[mpi][decomposition]") {
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::uint32_t> coord(0, (1u << 21) - 1);
  for (int n = 0; n < 1000; ++n) {
    const std::uint32_t i = coord(rng), j = coord(rng), k = coord(rng);
    REQUIRE(morton_key(i, j, k) == interleave(i, j, k));
  }
  REQUIRE(morton_key(1, 0, 0) == 1);
  REQUIRE(morton_key(0, 1, 0) == 2);
  REQUIRE(morton_key(0, 0, 1) == 4);
}

TEST_CASE("TileGrid numbers every tile once along the curve, in key order",
          "[mpi][decomposition]") {
  const TileGrid grid({0, 0, 0}, {3e-6, 5e-6, 2e-6}, {3, 5, 2});  // not powers of two
  REQUIRE(grid.count() == 30);
  std::vector<std::uint32_t> sorted(grid.curve().begin(), grid.curve().end());
  std::sort(sorted.begin(), sorted.end());
  std::vector<std::uint32_t> all(30);
  std::iota(all.begin(), all.end(), 0u);
  REQUIRE(sorted == all);
  for (std::size_t p = 0; p < grid.count(); ++p) {
    REQUIRE(grid.curve_position(grid.curve()[p]) == p);
    if (p > 0) {
      const auto a = grid.coordinates(grid.curve()[p - 1]), b = grid.coordinates(grid.curve()[p]);
      REQUIRE(interleave(a[0], a[1], a[2]) < interleave(b[0], b[1], b[2]));
    }
  }
}

TEST_CASE("tile_of: faces belong to the upper tile, the outside to the outer tiles",
          "[mpi][decomposition]") {
  const TileGrid grid({0, 0, 0}, {4e-6, 4e-6, 4e-6}, {4, 4, 4});
  const auto tile = [&](double x, double y, double z) {
    return grid.coordinates(grid.tile_of(Eigen::Vector3d(x, y, z)));
  };
  REQUIRE(tile(0.5e-6, 0.5e-6, 0.5e-6) == std::array<std::uint32_t, 3>{0, 0, 0});
  REQUIRE(tile(1e-6, 2e-6, 3e-6) == std::array<std::uint32_t, 3>{1, 2, 3});   // on faces
  REQUIRE(tile(4e-6, 4e-6, 4e-6) == std::array<std::uint32_t, 3>{3, 3, 3});   // the upper corner
  REQUIRE(tile(-1.0, 9.0, 2.5e-6) == std::array<std::uint32_t, 3>{0, 3, 2});  // outside
}

TEST_CASE("TileGrid refuses a box or counts it cannot tile", "[mpi][decomposition]") {
  using grains_test::contains;
  REQUIRE_THROWS_WITH(TileGrid({0, 0, 0}, {1, 0, 1}, {1, 1, 1}), contains("upper corner"));
  REQUIRE_THROWS_WITH(TileGrid({0, 0, 0}, {1, 1, 1}, {1, 0, 1}), contains("axis 1"));
  REQUIRE_THROWS_WITH(TileGrid::with_edge({0, 0, 0}, {1, 1, 1}, 0.0), contains("tile edge"));
  const TileGrid g = TileGrid::with_edge({0, 0, 0}, {10e-6, 3e-6, 0.5e-6}, 1e-6);
  REQUIRE(g.tiles() == std::array<std::uint32_t, 3>{10, 3, 1});
  for (int a = 0; a < 3; ++a) REQUIRE(g.edge()[a] >= 0.5e-6);
}

TEST_CASE("TileGrid::along_body_order: the bodies' stored order visits the tiles along the curve",
          "[mpi][decomposition]") {
  // Random centres in a box: sorted by the body order (state/body_order.hpp), their tiles' curve
  // positions never decrease, so a contiguous range of the curve holds a run of the stored order.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  grains::BodyArrays b;
  b.resize(5000);
  for (std::size_t i = 0; i < b.size(); ++i)
    b.set_position(i, {20e-6 * u(rng) - 3e-6, 9e-6 * u(rng), 14e-6 * u(rng) + 1e-6});
  Eigen::Vector3d lo = b.position(0), hi = b.position(0);
  for (std::size_t i = 1; i < b.size(); ++i) {
    lo = lo.cwiseMin(b.position(i));
    hi = hi.cwiseMax(b.position(i));
  }
  const auto grid = TileGrid::along_body_order(lo, hi, 1e-6);
  REQUIRE(grid.has_value());
  // The shortest axis (9 um) fits 8 tiles of 1 um, not 16: 2^3 on every axis.
  REQUIRE(grid->tiles() == std::array<std::uint32_t, 3>{8, 8, 8});
  for (int a = 0; a < 3; ++a) REQUIRE(grid->edge()[a] >= 1e-6);
  const auto order = grains::space_filling_order(b);
  std::size_t last = 0;
  for (const std::uint32_t i : order) {
    const std::size_t p = grid->curve_position(grid->tile_of(b.position(i)));
    REQUIRE(p >= last);
    last = p;
  }
  REQUIRE(last > 400);  // the bodies fill most of the 512 tiles
  // A box too thin for 4 tiles of the edge along an axis has none, nor a flat one.
  REQUIRE_FALSE(TileGrid::along_body_order(lo, hi, 2.5e-6).has_value());
  REQUIRE_FALSE(TileGrid::along_body_order({0, 0, 0}, {1e-5, 1e-5, 0}, 1e-6).has_value());
  REQUIRE_THROWS_WITH(TileGrid::along_body_order(lo, hi, 0.0), grains_test::contains("tile edge"));
}

TEST_CASE("cut_curve: contiguous ranges within one tile's cost of an even split",
          "[mpi][decomposition]") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const int ranks : {1, 2, 3, 4, 7, 16}) {
    for (const std::size_t n :
         {std::size_t{1}, std::size_t{5}, std::size_t{64}, std::size_t{1000}}) {
      std::vector<double> cost(n);
      for (double& c : cost) c = u(rng) < 0.2 ? 0.0 : std::pow(u(rng), 3);  // skewed, some empty
      const auto off = cut_curve(cost, ranks);
      REQUIRE(off.size() == static_cast<std::size_t>(ranks) + 1);
      REQUIRE(off.front() == 0);
      REQUIRE(off.back() == n);
      REQUIRE(std::is_sorted(off.begin(), off.end()));
      const double total = std::accumulate(cost.begin(), cost.end(), 0.0);
      const double largest = *std::max_element(cost.begin(), cost.end());
      for (int r = 0; r < ranks; ++r) {
        double load = 0.0;
        for (std::size_t p = off[r]; p < off[r + 1]; ++p) {
          load += cost[p];
          REQUIRE(owner_of(off, p) == r);
        }
        REQUIRE(load <= total / ranks + largest * (1 + 1e-12));
      }
      REQUIRE(cut_curve(cost, ranks) == off);  // the same inputs, the same cuts
    }
  }
}

TEST_CASE("cut_curve splits equal or zero costs by tile count", "[mpi][decomposition]") {
  const std::vector<double> zero(10, 0.0), one(10, 1.0);
  for (const auto* c : {&zero, &one}) {
    const auto off = cut_curve(*c, 3);
    for (int r = 0; r < 3; ++r) {
      const auto tiles = off[r + 1] - off[r];
      REQUIRE((tiles == 3 || tiles == 4));
    }
  }
  const auto many = cut_curve(std::vector<double>(2, 1.0), 5);  // more ranks than tiles: fine
  REQUIRE(many.back() == 2);
  int owning = 0;
  for (int r = 0; r < 5; ++r) owning += many[r + 1] > many[r];
  REQUIRE(owning == 2);
  using grains_test::contains;
  REQUIRE_THROWS_WITH(cut_curve(one, 0), contains("rank count"));
  REQUIRE_THROWS_WITH(cut_curve(std::vector<double>{1.0, -1.0}, 2), contains("finite and >= 0"));
}

TEST_CASE("ghost_tiles: every other rank's tile within the width, as a brute force finds them",
          "[mpi][decomposition]") {
  const TileGrid grid({0, 0, 0}, {6e-6, 5e-6, 7e-6}, {6, 5, 7});
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> cost(grid.count());
  for (double& c : cost) c = u(rng);
  const int ranks = 4;
  const auto off = cut_curve(cost, ranks);
  const auto rank_of_tile = [&](std::uint32_t t) { return owner_of(off, grid.curve_position(t)); };
  for (const double width : {0.0, 0.5e-6, 1e-6, 1.7e-6, 3.2e-6}) {
    std::vector<std::set<std::uint32_t>> ghosts(ranks);
    for (int r = 0; r < ranks; ++r) {
      const auto g = ghost_tiles(grid, off, r, width);
      REQUIRE(std::is_sorted(g.begin(), g.end()));
      ghosts[r] = std::set<std::uint32_t>(g.begin(), g.end());
      REQUIRE(ghosts[r].size() == g.size());
      std::set<std::uint32_t> brute;
      for (std::uint32_t t = 0; t < grid.count(); ++t) {
        if (rank_of_tile(t) != r) continue;
        for (std::uint32_t s = 0; s < grid.count(); ++s) {
          if (rank_of_tile(s) == r) continue;
          // Box-to-box distance by its definition: per axis, the gap between the intervals
          // [a, a + 1] and [b, b + 1] in tile edges (exact in doubles), times the edge.
          const auto a = grid.coordinates(t), b = grid.coordinates(s);
          double d2 = 0.0;
          for (int k = 0; k < 3; ++k) {
            const double lo_a = a[k], hi_a = lo_a + 1.0, lo_b = b[k], hi_b = lo_b + 1.0;
            const double gap = std::max({0.0, lo_b - hi_a, lo_a - hi_b}) * grid.edge()[k];
            d2 += gap * gap;
          }
          if (std::sqrt(d2) <= width * (1 + 1e-12)) brute.insert(s);  // at the width: in
        }
      }
      INFO("width " << width << " m, rank " << r);
      REQUIRE(ghosts[r] == brute);
    }
    for (int r = 0; r < ranks; ++r)  // symmetric: r sees s's tiles where s sees r's
      for (int s = 0; s < ranks; ++s) {
        const bool r_sees_s = std::any_of(ghosts[r].begin(), ghosts[r].end(),
                                          [&](std::uint32_t t) { return rank_of_tile(t) == s; });
        const bool s_sees_r = std::any_of(ghosts[s].begin(), ghosts[s].end(),
                                          [&](std::uint32_t t) { return rank_of_tile(t) == r; });
        REQUIRE(r_sees_s == s_sees_r);
      }
  }
}

TEST_CASE("ghost_width covers contacts through the skin and long-range pairs",
          "[mpi][decomposition]") {
  REQUIRE(ghost_width(0.2e-6, 0.05e-6) == 2 * 0.2e-6 + 0.05e-6);
  REQUIRE(ghost_width(0.2e-6, 0.05e-6, 0.9e-6, 0.1e-6) == 0.9e-6 + 0.1e-6);
  REQUIRE_THROWS_WITH(ghost_width(-1.0, 0.0), grains_test::contains("finite and >= 0"));
}

}  // namespace file_test_decomposition
