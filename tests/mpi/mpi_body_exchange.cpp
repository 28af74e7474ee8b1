// grains::mpi::migrate and GhostExchange on R ranks (run by CTest at 1 to 4 ranks), against the
// serial answer every rank computes from all the bodies (each rank draws the same ones): after a
// migration each rank holds exactly the bodies of its tiles, every array bit-identical to the
// body's own, ordered by (curve position, id), and the ranks' bodies in rank order are every body
// once in the one order the serial answer gives for any R; the ghosts are exactly the bodies of
// the ghost tiles, in that order, and every body within the ghost width of an owned body is owned
// or a ghost; update() carries the moving fields bit for bit. Bodies start on the wrong ranks,
// lie on tile faces and outside the box, move across tiles, and a rebalancing moves them between
// ranks without changing a bit. Exit status 0 when every check holds on every rank.
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <grains/mpi/body_exchange.hpp>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "mpi_program.hpp"

namespace {
using namespace grains::mpi;
using grains_mpi_test::same_bits;

constexpr std::size_t extra_per_body = 4;

/// Every body, the same on every rank: state arrays of distinct random doubles, positions in a
/// box (a fifth on a tile face, a tenth outside the box).
BodyBlock all_bodies(std::size_t n, const TileGrid& grid, const Eigen::Vector3d& lower,
                     const Eigen::Vector3d& upper) {
  BodyBlock b;
  b.extra_per_body = extra_per_body;
  b.resize(n);
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    b.id[i] = 1000 + 7 * i;  // not the index: ids are the caller's numbers
    for (auto* a : b.bodies.arrays()) (*a)[i] = u(rng) * 1e-3 + 1e-9 * static_cast<double>(i);
    for (std::size_t k = 0; k < extra_per_body; ++k) b.extra[i * extra_per_body + k] = u(rng);
    Eigen::Vector3d x;
    for (int a = 0; a < 3; ++a) x[a] = lower[a] + u(rng) * (upper[a] - lower[a]);
    if (i % 5 == 0) {  // on a face between tiles
      const int a = static_cast<int>(i / 5 % 3);
      x[a] = lower[a] + grid.edge()[a] * std::floor(u(rng) * grid.tiles()[a]);
    }
    if (i % 10 == 3) {  // outside the box, below or above
      const int a = static_cast<int>(i % 3);
      x[a] = i % 20 == 3 ? lower[a] - 1e-7 : upper[a] + 1e-7;
    }
    b.bodies.set_position(i, x);
  }
  return b;
}

/// The body of id `id` in `all` (ids are 1000 + 7 i).
std::size_t index_of(std::uint64_t id) { return static_cast<std::size_t>((id - 1000) / 7); }

struct Checker {
  int rank, ranks, failures = 0;
  void fail(const std::string& what) {
    if (failures < 20) std::printf("rank %d of %d: %s\n", rank, ranks, what.c_str());
    ++failures;
  }
  /// `got` holds exactly the bodies of `all` whose ids are `ids`, in that order, every double
  /// bit-identical.
  void same_bodies(const BodyBlock& got, const BodyBlock& all,
                   const std::vector<std::uint64_t>& ids, const std::string& what) {
    if (got.id != ids) {
      fail(what + ": " + std::to_string(got.size()) + " bodies, expected " +
           std::to_string(ids.size()) + " (or another order)");
      return;
    }
    if (got.extra_per_body != all.extra_per_body) fail(what + ": extra_per_body");
    const auto ga = got.bodies.arrays();
    const auto aa = all.bodies.arrays();
    for (std::size_t g = 0; g < got.size(); ++g) {
      const std::size_t i = index_of(ids[g]);
      for (std::size_t k = 0; k < ga.size(); ++k)
        if (!same_bits((*ga[k])[g], (*aa[k])[i])) {
          fail(what + ": body " + std::to_string(ids[g]) + " array " +
               grains::BodyArrays::array_names[k]);
          return;
        }
      for (std::size_t k = 0; k < extra_per_body; ++k)
        if (!same_bits(got.extra[g * extra_per_body + k], all.extra[i * extra_per_body + k])) {
          fail(what + ": body " + std::to_string(ids[g]) + " extra");
          return;
        }
    }
  }
};

/// The ids rank r owns and keeps as ghosts under `layout`, from all bodies, in (curve, id) order.
std::pair<std::vector<std::uint64_t>, std::vector<std::uint64_t>> serial_answer(
    const RankLayout& layout, const BodyBlock& all, int r) {
  std::set<std::uint32_t> ghost;
  for (const auto t : ghost_tiles(layout.grid(), layout.offsets(), r, layout.ghost_width()))
    ghost.insert(t);
  std::vector<std::pair<std::pair<std::uint32_t, std::uint64_t>, bool>> mine;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const std::uint32_t t = layout.tile_of(all.bodies, i);
    if (layout.owner_of_tile(t) == r)
      mine.push_back({layout.order_key(all, i), true});
    else if (ghost.count(t))
      mine.push_back({layout.order_key(all, i), false});
  }
  std::sort(mine.begin(), mine.end());
  std::vector<std::uint64_t> owned, ghosts;
  for (const auto& [key, own] : mine) (own ? owned : ghosts).push_back(key.second);
  return {owned, ghosts};
}

/// Every rank's owned ids gathered in rank order on every rank.
std::vector<std::uint64_t> gathered_ids(const BodyBlock& owned) {
  int ranks = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  const int n = static_cast<int>(owned.size());
  std::vector<int> counts(static_cast<std::size_t>(ranks)), displs(counts.size() + 1, 0);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  for (std::size_t r = 0; r < counts.size(); ++r) displs[r + 1] = displs[r] + counts[r];
  std::vector<std::uint64_t> all(static_cast<std::size_t>(displs.back()));
  MPI_Allgatherv(owned.id.data(), n, MPI_UINT64_T, all.data(), counts.data(), displs.data(),
                 MPI_UINT64_T, MPI_COMM_WORLD);
  return all;
}

/// One layout: migrate from `held`, check owned and ghosts, update the moving fields, check.
void check_layout(Checker& c, const RankLayout& layout, BodyBlock& held, BodyBlock& all,
                  const std::string& what) {
  migrate(layout, held);
  const auto [owned_ids, ghost_ids] = serial_answer(layout, all, c.rank);
  c.same_bodies(held, all, owned_ids, what + ", owned");
  // The one order for any rank count: all bodies by (curve, id).
  std::vector<std::pair<std::uint32_t, std::uint64_t>> keys;
  for (std::size_t i = 0; i < all.size(); ++i) keys.push_back(layout.order_key(all, i));
  std::sort(keys.begin(), keys.end());
  std::vector<std::uint64_t> serial;
  for (const auto& k : keys) serial.push_back(k.second);
  if (gathered_ids(held) != serial) c.fail(what + ": the ranks' bodies in rank order");

  BodyBlock ghosts;
  GhostExchange exchange(layout, held, ghosts);
  c.same_bodies(ghosts, all, ghost_ids, what + ", ghosts");
  // Every body within the ghost width of an owned one is here.
  std::set<std::uint64_t> here(held.id.begin(), held.id.end());
  here.insert(ghosts.id.begin(), ghosts.id.end());
  for (std::size_t g = 0; g < held.size(); ++g)
    for (std::size_t j = 0; j < all.size(); ++j)
      if ((held.bodies.position(g) - all.bodies.position(j)).norm() <= layout.ghost_width() &&
          !here.count(all.id[j])) {
        c.fail(what + ": body " + std::to_string(all.id[j]) + " near owned body " +
               std::to_string(held.id[g]) + " is neither owned nor a ghost");
        break;
      }
  // A step's change: every moving field of every body, the same change on every rank's copy of
  // all, and update() brings it to the ghosts; the forces stay as they were.
  for (auto* a : grains::mpi::detail::moving_arrays(held.bodies))
    for (double& v : *a) v = std::nextafter(v, 1.0);
  for (auto* a : grains::mpi::detail::moving_arrays(all.bodies))
    for (double& v : *a) v = std::nextafter(v, 1.0);
  exchange.update(held, ghosts);
  c.same_bodies(ghosts, all, ghost_ids, what + ", ghosts after update()");
  c.same_bodies(held, all, owned_ids, what + ", owned after the change");
}

}  // namespace

int main(int argc, char** argv) {
  const grains_mpi_test::World world(argc, argv);
  Checker c{world.rank, world.ranks};
  const Eigen::Vector3d lower(0.0, 0.0, 0.0), upper(4e-6, 3e-6, 6e-6);
  const TileGrid grid(lower, upper, {4, 3, 5});
  const double width = 1.3e-6;  // more than a tile's edge: ghosts two tiles away
  BodyBlock all = all_bodies(700, grid, lower, upper);
  const std::size_t tiles = grid.count();

  try {
    // Bodies start on the wrong ranks: rank r holds every R-th one.
    BodyBlock held;
    held.extra_per_body = extra_per_body;
    for (std::size_t i = static_cast<std::size_t>(c.rank); i < all.size();
         i += static_cast<std::size_t>(c.ranks)) {
      held.resize(held.size() + 1);
      std::vector<double> rec(grains::mpi::detail::record_size(all));
      grains::mpi::detail::pack_body(all, i, rec.data());
      grains::mpi::detail::unpack_body(held, held.size() - 1, rec.data());
    }
    const std::vector<double> even(tiles, 0.0);
    check_layout(c, RankLayout(grid, cut_curve(even, c.ranks), width), held, all, "by tile count");

    // A drift: every body moves up to half a tile's edge, many across faces.
    std::mt19937_64 rng(99);
    std::uniform_real_distribution<double> d(-0.5, 0.5);
    for (std::size_t i = 0; i < all.size(); ++i)
      all.bodies.set_position(i, all.bodies.position(i) + d(rng) * grid.edge());
    for (std::size_t g = 0; g < held.size(); ++g)
      held.bodies.set_position(g, all.bodies.position(index_of(held.id[g])));
    check_layout(c, RankLayout(grid, cut_curve(even, c.ranks), width), held, all, "after a drift");

    // A rebalancing: costs rising along the curve move the cuts and about half the bodies.
    std::vector<double> rising(tiles);
    for (std::size_t p = 0; p < tiles; ++p) rising[p] = static_cast<double>(p * p);
    check_layout(c, RankLayout(grid, cut_curve(rising, c.ranks), width), held, all,
                 "after rebalancing");

    // Two tiles for R ranks: a rank without a tile holds no body and keeps no ghost.
    const TileGrid two(lower, upper, {1, 1, 2});
    check_layout(c, RankLayout(two, cut_curve(std::vector<double>(2, 0.0), c.ranks), width), held,
                 all, "two tiles");
  } catch (const std::exception& e) {
    c.fail(std::string("threw: ") + e.what());
  }
  // Refusals name what is wrong (no communication before them).
  try {
    RankLayout(grid, {0, tiles}, width);
    if (c.ranks != 1) c.fail("cuts for one rank on several were accepted");
  } catch (const std::invalid_argument& e) {
    if (c.ranks == 1 || std::string(e.what()).find("rank count + 1") == std::string::npos)
      c.fail(std::string("the cuts' refusal: ") + e.what());
  }

  const int all_failures = world.all_failures(c.failures);
  if (c.rank == 0) std::printf("%d ranks: %d failed checks\n", c.ranks, all_failures);
  return all_failures == 0 ? 0 : 1;
}
