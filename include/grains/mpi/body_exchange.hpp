#pragma once
// grains::mpi::BodyBlock, RankLayout, migrate() and GhostExchange: whole bodies between ranks, on
// the decomposition of mpi/decomposition.hpp (docs/mpi.md, "Bodies between ranks").
//
// A rank owns the bodies whose centre of mass lies in one of its tiles. migrate() sends every
// other body to its owner and orders each rank's bodies by (curve position of their tile, global
// id), so that the ranks' bodies taken in rank order are every body once, in one order that does
// not depend on the rank count. A GhostExchange, built when the neighbour lists are rebuilt,
// copies to each rank the bodies of the tiles it keeps as ghosts (ghost_tiles), in the same
// order; between rebuilds update() sends only what a step changes (positions, velocities,
// orientations, angular velocities) to the same ranks, one message each way per neighbour.
// Doubles travel as their bits, so a ghost is bit-identical to its owner's body. Needs MPI (link
// grains::mpi); migrate(), GhostExchange's constructor and update() are collective over the
// layout's communicator, and every rank must pass the same grid, cuts and width.
#include <mpi.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/mpi/check.hpp>
#include <grains/mpi/decomposition.hpp>
#include <grains/state/body_arrays.hpp>
#include <limits>
#include <numeric>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace grains::mpi {

/// Bodies as one rank holds them: their state, their global numbers and the doubles of their own
/// that travel with them (sphere offsets and radii, a material, ...: extra_per_body per body).
struct BodyBlock {
  BodyArrays bodies;
  std::vector<std::uint64_t> id;   ///< [body] its global number, unique over all ranks
  std::size_t extra_per_body = 0;  ///< doubles per body in extra
  std::vector<double> extra;       ///< [body * extra_per_body + k]

  std::size_t size() const noexcept { return id.size(); }
  void resize(std::size_t n) {
    bodies.resize(n);
    id.resize(n);
    extra.resize(n * extra_per_body);
  }
};

/// Where bodies go: the tiles, their cuts among the ranks of `comm` and the ghost width [m]
/// (ghost_width), checked on construction. The same on every rank.
class RankLayout {
 public:
  RankLayout(TileGrid grid, std::vector<std::size_t> offsets, double ghost_width,
             MPI_Comm comm = MPI_COMM_WORLD)
      : grid_(std::move(grid)), offsets_(std::move(offsets)), width_(ghost_width), comm_(comm) {
    constexpr const char* where = "grains::mpi::RankLayout";
    detail::check(MPI_Comm_rank(comm_, &rank_), where, "MPI_Comm_rank");
    detail::check(MPI_Comm_size(comm_, &ranks_), where, "MPI_Comm_size");
    if (offsets_.size() != static_cast<std::size_t>(ranks_) + 1 || offsets_.front() != 0 ||
        offsets_.back() != grid_.count() || !std::is_sorted(offsets_.begin(), offsets_.end()))
      throw std::invalid_argument(
          "grains::mpi::RankLayout: the cuts must be the communicator's rank count + 1 ascending "
          "curve offsets from 0 to the tile count (cut_curve(cost, ranks)); got " +
          std::to_string(offsets_.size()) + " for " + std::to_string(ranks_) + " ranks");
    if (!(std::isfinite(width_) && width_ >= 0.0))
      throw std::invalid_argument(
          "grains::mpi::RankLayout: the ghost width must be finite and >= 0 [m]");
    ghost_tiles_.resize(static_cast<std::size_t>(ranks_));
  }

  const TileGrid& grid() const noexcept { return grid_; }
  std::span<const std::size_t> offsets() const noexcept { return offsets_; }
  double ghost_width() const noexcept { return width_; }  ///< [m]
  MPI_Comm comm() const noexcept { return comm_; }
  int rank() const noexcept { return rank_; }
  int ranks() const noexcept { return ranks_; }

  /// ghost_tiles() of rank r under these cuts, computed once per rank asked (a layout lives from
  /// one cut of the curve to the next, over many rebuilds).
  const std::vector<std::uint32_t>& ghost_tiles_of(int r) const {
    auto& cached = ghost_tiles_.at(static_cast<std::size_t>(r));
    if (!cached) cached = ghost_tiles(grid_, offsets_, r, width_);
    return *cached;
  }
  /// The rank owning tile t.
  int owner_of_tile(std::size_t t) const { return owner_of(offsets_, grid_.curve_position(t)); }
  /// The tile of body i's centre of mass.
  std::uint32_t tile_of(const BodyArrays& b, std::size_t i) const {
    return grid_.tile_of(Eigen::Vector3d(b.x[i], b.y[i], b.z[i]));
  }
  /// Body i's place in the order every rank keeps: its tile's curve position, then its id.
  std::pair<std::uint32_t, std::uint64_t> order_key(const BodyBlock& block, std::size_t i) const {
    return {grid_.curve_position(tile_of(block.bodies, i)), block.id[i]};
  }

 private:
  TileGrid grid_;
  std::vector<std::size_t> offsets_;
  double width_;
  MPI_Comm comm_;
  int rank_ = 0, ranks_ = 1;
  mutable std::vector<std::optional<std::vector<std::uint32_t>>> ghost_tiles_;  ///< [rank]
};

namespace detail {

/// Doubles per body on the wire: the id's bits, the 30 state arrays, the extras.
inline std::size_t record_size(const BodyBlock& b) {
  return 1 + BodyArrays::array_names.size() + b.extra_per_body;
}

inline void pack_body(const BodyBlock& b, std::size_t i, double* out) {
  *out++ = std::bit_cast<double>(b.id[i]);
  for (const auto* a : b.bodies.arrays()) *out++ = (*a)[i];
  for (std::size_t k = 0; k < b.extra_per_body; ++k) *out++ = b.extra[i * b.extra_per_body + k];
}

inline void unpack_body(BodyBlock& b, std::size_t i, const double* in) {
  b.id[i] = std::bit_cast<std::uint64_t>(*in++);
  for (auto* a : b.bodies.arrays()) (*a)[i] = *in++;
  for (std::size_t k = 0; k < b.extra_per_body; ++k) b.extra[i * b.extra_per_body + k] = *in++;
}

/// `block` reordered by layout.order_key: a total order (the ids are unique).
inline void sort_bodies(const RankLayout& layout, BodyBlock& block) {
  const std::size_t n = block.size();
  // (key, place) sorted by value: the keys are unique, and read in order rather than by index.
  std::vector<std::pair<std::pair<std::uint32_t, std::uint64_t>, std::size_t>> key(n);
  for (std::size_t i = 0; i < n; ++i) key[i] = {layout.order_key(block, i), i};
  if (std::is_sorted(key.begin(), key.end())) return;
  std::sort(key.begin(), key.end());
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = key[i].second;
  // Each array gathered through the order into one scratch array, which then takes its place: a
  // read and a write of each array, no buffer of whole records (a rebuild's largest copy).
  AlignedVector<double> scratch(n);
  for (auto* a : block.bodies.arrays()) {
    for (std::size_t i = 0; i < n; ++i) scratch[i] = (*a)[order[i]];
    a->swap(scratch);
  }
  std::vector<std::uint64_t> id(n);
  for (std::size_t i = 0; i < n; ++i) id[i] = block.id[order[i]];
  block.id.swap(id);
  const std::size_t e = block.extra_per_body;
  std::vector<double> extra(n * e);
  for (std::size_t i = 0; i < n; ++i)
    std::copy_n(block.extra.data() + order[i] * e, e, extra.data() + i * e);
  block.extra.swap(extra);
}

/// MPI counts and displacements are ints: refused past them.
inline int as_count(std::size_t n, const char* where) {
  if (n > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw std::length_error(std::string(where) +
                            ": a message of more than 2^31 - 1 doubles; use more ranks");
  return static_cast<int>(n);
}

/// The arrays a GhostExchange's update() sends, in its order: positions, velocities,
/// orientations, body- and world-frame angular velocities (b const or not).
template <class Bodies>
auto moving_arrays(Bodies& b) {
  return std::array{&b.x,  &b.y,  &b.z,  &b.vx, &b.vy, &b.vz,  &b.q0,  &b.q1,
                    &b.q2, &b.q3, &b.wx, &b.wy, &b.wz, &b.owx, &b.owy, &b.owz};
}

}  // namespace detail

/// Sends every body of `block` whose tile another rank owns to that rank and takes the bodies
/// sent here; after it `block` holds exactly this rank's bodies, ordered by (curve position of
/// their tile, id). Collective. A rank may hold any bodies before (all of them, none, another
/// rank's): the result is the same.
inline void migrate(const RankLayout& layout, BodyBlock& block) {
  constexpr const char* where = "grains::mpi::migrate";
  const std::size_t R = static_cast<std::size_t>(layout.ranks());
  const std::size_t w = detail::record_size(block);
  const std::size_t n = block.size();
  std::vector<int> dest(n);
  std::vector<std::size_t> leaving(R, 0);
  for (std::size_t i = 0; i < n; ++i) {
    dest[i] = layout.owner_of_tile(layout.tile_of(block.bodies, i));
    ++leaving[static_cast<std::size_t>(dest[i])];
  }
  const auto me = static_cast<std::size_t>(layout.rank());
  std::vector<int> send_counts(R), send_displs(R + 1, 0);
  for (std::size_t r = 0; r < R; ++r) {
    send_counts[r] = detail::as_count(r == me ? 0 : leaving[r] * w, where);
    send_displs[r + 1] = detail::as_count(std::size_t(send_displs[r]) + send_counts[r], where);
  }
  std::vector<double> out(static_cast<std::size_t>(send_displs[R]));
  std::vector<std::size_t> fill(send_displs.begin(), send_displs.end() - 1);
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = static_cast<std::size_t>(dest[i]);
    if (dest[i] == layout.rank()) continue;
    detail::pack_body(block, i, out.data() + fill[r]);
    fill[r] += w;
  }
  std::vector<int> recv_counts(R), recv_displs(R + 1, 0);
  detail::check(
      MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, layout.comm()),
      where, "MPI_Alltoall of the counts");
  for (std::size_t r = 0; r < R; ++r) recv_displs[r + 1] = recv_displs[r] + recv_counts[r];
  std::vector<double> in(static_cast<std::size_t>(recv_displs[R]));
  detail::check(
      MPI_Alltoallv(out.data(), send_counts.data(), send_displs.data(), MPI_DOUBLE, in.data(),
                    recv_counts.data(), recv_displs.data(), MPI_DOUBLE, layout.comm()),
      where, "MPI_Alltoallv of the bodies");
  // Keep this rank's own bodies in place, then append those received.
  std::size_t kept = 0;
  std::vector<double> record(w);
  for (std::size_t i = 0; i < n; ++i) {
    if (dest[i] != layout.rank()) continue;
    if (kept != i) {
      detail::pack_body(block, i, record.data());
      detail::unpack_body(block, kept, record.data());
    }
    ++kept;
  }
  const std::size_t arrived = in.size() / w;
  block.resize(kept + arrived);
  for (std::size_t k = 0; k < arrived; ++k) detail::unpack_body(block, kept + k, in.data() + k * w);
  detail::sort_bodies(layout, block);
}

/// The ghosts of one neighbour-list period: built from the owned bodies (each rank's after
/// migrate()), it fills `ghosts` with every body of the tiles this rank keeps as ghosts, ordered
/// as migrate() orders owned bodies; update() then refreshes what a step changes.
class GhostExchange {
 public:
  /// The fields update() sends: positions, velocities, orientations, both angular velocities.
  static constexpr std::size_t moving_fields = 16;

  /// `previous` (the exchange this one replaces, on every rank or on none): its neighbour graph
  /// is taken over where every rank's neighbours are unchanged, since making one is a collective
  /// of several reductions.
  GhostExchange(const RankLayout& layout, const BodyBlock& owned, BodyBlock& ghosts,
                GhostExchange* previous = nullptr) {
    constexpr const char* where = "grains::mpi::GhostExchange";
    const auto& mine = layout.ghost_tiles_of(layout.rank());
    for (const std::uint32_t t : mine) neighbours_.push_back(layout.owner_of_tile(t));
    std::sort(neighbours_.begin(), neighbours_.end());
    neighbours_.erase(std::unique(neighbours_.begin(), neighbours_.end()), neighbours_.end());
    // The ghost relation is symmetric (ghost_tiles): the ranks this one receives from are the
    // ranks it sends to. Which of its tiles each of them keeps:
    std::vector<std::vector<std::uint8_t>> wanted(
        neighbours_.size(), std::vector<std::uint8_t>(layout.grid().count(), 0));
    for (std::size_t k = 0; k < neighbours_.size(); ++k)
      for (const std::uint32_t t : layout.ghost_tiles_of(neighbours_[k])) wanted[k][t] = 1;
    send_.assign(neighbours_.size(), {});
    for (std::size_t i = 0; i < owned.size(); ++i) {
      const std::uint32_t t = layout.tile_of(owned.bodies, i);
      for (std::size_t k = 0; k < neighbours_.size(); ++k)
        if (wanted[k][t]) send_[k].push_back(i);  // in owned order: ascending (curve, id)
    }
    const int degree = detail::as_count(neighbours_.size(), where);
    int same = previous != nullptr && previous->graph_ != MPI_COMM_NULL &&
               previous->neighbours_ == neighbours_;
    if (previous != nullptr)
      detail::check(MPI_Allreduce(MPI_IN_PLACE, &same, 1, MPI_INT, MPI_LAND, layout.comm()), where,
                    "MPI_Allreduce of the unchanged neighbours");
    if (same)
      graph_ = std::exchange(previous->graph_, MPI_COMM_NULL);
    else
      detail::check(MPI_Dist_graph_create_adjacent(layout.comm(), degree, neighbours_.data(),
                                                   MPI_UNWEIGHTED, degree, neighbours_.data(),
                                                   MPI_UNWEIGHTED, MPI_INFO_NULL, 0, &graph_),
                    where, "MPI_Dist_graph_create_adjacent");
    std::vector<int> bodies_out(neighbours_.size()), bodies_in(neighbours_.size());
    for (std::size_t k = 0; k < send_.size(); ++k)
      bodies_out[k] = detail::as_count(send_[k].size(), where);
    detail::check(
        MPI_Neighbor_alltoall(bodies_out.data(), 1, MPI_INT, bodies_in.data(), 1, MPI_INT, graph_),
        where, "MPI_Neighbor_alltoall of the ghost counts");
    recv_bodies_ = std::move(bodies_in);
    const std::size_t w = detail::record_size(owned);
    std::vector<double> out, in;
    std::vector<int> sc, sd, rc, rd;
    layout_counts(w, sc, sd, rc, rd);
    out.resize(static_cast<std::size_t>(sd.back()));
    for (std::size_t k = 0; k < send_.size(); ++k)
      for (std::size_t m = 0; m < send_[k].size(); ++m)
        detail::pack_body(owned, send_[k][m], out.data() + static_cast<std::size_t>(sd[k]) + m * w);
    in.resize(static_cast<std::size_t>(rd.back()));
    exchange(out, sc, sd, in, rc, rd, where);
    ghosts.extra_per_body = owned.extra_per_body;
    ghosts.resize(in.size() / w);
    for (std::size_t g = 0; g < ghosts.size(); ++g)
      detail::unpack_body(ghosts, g, in.data() + g * w);
    // Neighbours ascend by rank and own ascending stretches of the curve, each sending in its
    // owned order: `ghosts` is in (curve, id) order.
  }

  GhostExchange(const GhostExchange&) = delete;
  GhostExchange& operator=(const GhostExchange&) = delete;
  GhostExchange(GhostExchange&& o) noexcept { *this = std::move(o); }
  GhostExchange& operator=(GhostExchange&& o) noexcept {
    if (this != &o) {
      free();
      graph_ = std::exchange(o.graph_, MPI_COMM_NULL);
      neighbours_ = std::move(o.neighbours_);
      send_ = std::move(o.send_);
      recv_bodies_ = std::move(o.recv_bodies_);
      update_ = std::move(o.update_);
    }
    return *this;
  }
  ~GhostExchange() { free(); }

  /// The moving fields of the same bodies as at construction, from `owned` (unchanged in
  /// membership and order since) to `ghosts`. Collective over the neighbours.
  void update(const BodyBlock& owned, BodyBlock& ghosts) {
    update(owned.bodies, {}, ghosts.bodies, {}, ghosts.size());
  }
  /// update() between a rank's own arrays: slot k of the owned block is body owned_at[k] of
  /// `from`, ghost g goes to body ghost_at[g] of `to` (each empty: the slot itself), so that no
  /// block is copied on the way. Collective over the neighbours.
  void update(const BodyArrays& from, std::span<const std::size_t> owned_at, BodyArrays& to,
              std::span<const std::size_t> ghost_at, std::size_t ghosts) {
    constexpr const char* where = "grains::mpi::GhostExchange::update";
    // The counts and buffers of an update are the same for the exchange's life: laid out once.
    UpdateLayout& u = update_;
    if (u.sd.empty()) {
      layout_counts(moving_fields, u.sc, u.sd, u.rc, u.rd);
      u.out.resize(static_cast<std::size_t>(u.sd.back()));
      u.in.resize(static_cast<std::size_t>(u.rd.back()));
    }
    if (u.in.size() != ghosts * moving_fields)
      throw std::invalid_argument(std::string(where) +
                                  ": the ghosts are not the ones this exchange built");
    // Each neighbour's message field by field (its bodies' x, then their y, ...): a pass reads
    // one array at ascending places and writes one run, where body by body it would touch
    // sixteen arrays' lines per body.
    const auto fields = detail::moving_arrays(from);
    for (std::size_t k = 0; k < send_.size(); ++k) {
      const std::size_t n = send_[k].size();
      for (std::size_t f = 0; f < moving_fields; ++f) {
        const double* a = fields[f]->data();
        double* o = u.out.data() + static_cast<std::size_t>(u.sd[k]) + f * n;
        for (std::size_t m = 0; m < n; ++m) {
          const std::size_t slot = send_[k][m];
          o[m] = a[owned_at.empty() ? slot : owned_at[slot]];
        }
      }
    }
    exchange(u.out, u.sc, u.sd, u.in, u.rc, u.rd, where);
    const auto into = detail::moving_arrays(to);
    for (std::size_t k = 0; k < recv_bodies_.size(); ++k) {
      // Neighbour k's ghosts follow those of the neighbours before it.
      const std::size_t n = static_cast<std::size_t>(recv_bodies_[k]);
      const std::size_t g0 = static_cast<std::size_t>(u.rd[k]) / moving_fields;
      for (std::size_t f = 0; f < moving_fields; ++f) {
        double* a = into[f]->data();
        const double* i = u.in.data() + static_cast<std::size_t>(u.rd[k]) + f * n;
        for (std::size_t m = 0; m < n; ++m) a[ghost_at.empty() ? g0 + m : ghost_at[g0 + m]] = i[m];
      }
    }
  }

  /// The ranks this one exchanges ghosts with, ascending.
  const std::vector<int>& neighbours() const noexcept { return neighbours_; }
  /// Bodies sent to and received from the neighbours per update().
  std::size_t bodies_sent() const noexcept {
    std::size_t s = 0;
    for (const auto& v : send_) s += v.size();
    return s;
  }
  std::size_t bodies_received() const noexcept {
    return static_cast<std::size_t>(std::accumulate(recv_bodies_.begin(), recv_bodies_.end(), 0));
  }

 private:
  void layout_counts(std::size_t per_body, std::vector<int>& sc, std::vector<int>& sd,
                     std::vector<int>& rc, std::vector<int>& rd) const {
    const std::size_t K = neighbours_.size();
    sc.assign(K, 0);
    rc.assign(K, 0);
    sd.assign(K + 1, 0);
    rd.assign(K + 1, 0);
    for (std::size_t k = 0; k < K; ++k) {
      sc[k] = detail::as_count(send_[k].size() * per_body, "grains::mpi::GhostExchange");
      rc[k] = detail::as_count(static_cast<std::size_t>(recv_bodies_[k]) * per_body,
                               "grains::mpi::GhostExchange");
      sd[k + 1] = sd[k] + sc[k];
      rd[k + 1] = rd[k] + rc[k];
    }
  }

  void exchange(const std::vector<double>& out, const std::vector<int>& sc,
                const std::vector<int>& sd, std::vector<double>& in, const std::vector<int>& rc,
                const std::vector<int>& rd, const char* where) const {
    detail::check(MPI_Neighbor_alltoallv(out.data(), sc.data(), sd.data(), MPI_DOUBLE, in.data(),
                                         rc.data(), rd.data(), MPI_DOUBLE, graph_),
                  where, "MPI_Neighbor_alltoallv of the ghosts");
  }

  void free() noexcept {
    if (graph_ != MPI_COMM_NULL) MPI_Comm_free(&graph_);
  }

  MPI_Comm graph_ = MPI_COMM_NULL;              ///< the neighbour graph (this rank's neighbours)
  std::vector<int> neighbours_;                 ///< ascending ranks
  std::vector<std::vector<std::size_t>> send_;  ///< [neighbour] owned bodies it keeps, ascending
  std::vector<int> recv_bodies_;                ///< [neighbour] bodies received from it
  /// update()'s counts, displacements and buffers (empty until its first call)
  struct UpdateLayout {
    std::vector<int> sc, sd, rc, rd;
    std::vector<double> out, in;
  } update_;
};

}  // namespace grains::mpi
