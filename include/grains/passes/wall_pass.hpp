#pragma once
// grains::detail::WallPass: the sphere-wall contacts of a step, in the passes of the sphere
// contacts (ContactPass::run_on_share): the candidates of all planes in one list
// (plane by plane, spheres ascending: the spheres within r + skin of the plane since the last
// neighbour-list rebuild), a branch-free touch test per piece of `chunk` candidates, the touching
// ones placed at their pieces' offsets, blocks of 64 through the contact law as for pairs (R* = r,
// m* = m_I, the plane's normal per lane), and each body summing its own wall contacts (forces,
// torques and energy terms) in list order. grains::Simulation owns one when its pack has walls
// and a contact law, and runs
//
//   touch_test (pieces, any thread) -> count (serial) -> list_touching (pieces) -> block (blocks)
//   -> the fastest first impact (serial) -> gather (each body, its thread).
//
// The pieces are split evenly among the threads (walls are a small part of the work); none writes
// what another reads, so the result is the same for any thread count.
#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <grains/concepts/boundary.hpp>
#include <grains/passes/contact_working_set.hpp>
#include <grains/passes/groups.hpp>
#include <grains/state/body_arrays.hpp>
#include <iterator>
#include <ranges>
#include <span>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace grains::detail {

template <class History>
class WallPass {
 public:
  static constexpr std::size_t chunk = 1024;  ///< candidates per piece of the touch test

  /// At initialize(): the planes, and every sphere inside them without overlap (with
  /// accept_overlaps, inside); refused naming the sphere by name(s) ("particle 3 (primary sphere
  /// 7)"). The candidates come with the first neighbour list (its skin).
  template <class Planes, class Name>
  void start(const Planes& planes, const SphereArrays& S, bool accept_overlaps, Name&& name) {
    set_planes(planes);
    history_.clear();
    active_.clear();
    candidates_.clear();
    offsets_.clear();
    for (std::size_t k = 0; k < planes_.size(); ++k)
      for (std::size_t s = 0; s < S.size(); ++s) {
        const double d = planes_[k].signed_distance(S.position(s));
        if (d < (accept_overlaps ? 0.0 : S.radius[s])) {
          std::ostringstream os;
          os.precision(6);
          os << "grains::Simulation::initialize: " << name(s) << " "
             << (d < 0.0 ? "lies outside" : "overlaps") << " wall " << k
             << " at the start (distance " << d << " m from the plane, radius " << S.radius[s]
             << " m); place every sphere inside the walls without overlap";
          throw std::invalid_argument(os.str());
        }
      }
  }
  template <class Planes>
  void set_planes(const Planes& planes) {
    planes_.assign(std::ranges::begin(planes), std::ranges::end(planes));
  }
  /// Whether a candidate list exists (none before the first rebuild).
  bool listed() const { return !offsets_.empty(); }

  /// The spheres within r + skin of each plane (every sphere for an infinite skin); with the
  /// neighbour list's skin the Verlet argument holds for walls too (a sphere moves less than
  /// skin / 2 between rebuilds, a wall not at all), so the touch test visits only these until the
  /// next rebuild. Live contacts keep their history: old and new lists are both sorted by
  /// (plane, sphere), so one merge pairs them, as for the sphere pairs.
  void rebuild(const SphereArrays& S, std::size_t bodies, double skin) {
    const std::size_t ns = S.size();
    saved_keys_.clear();
    saved_history_.clear();
    for (std::size_t k = 0; k + 1 < offsets_.size(); ++k)
      for (std::size_t m = offsets_[k]; m < offsets_[k + 1]; ++m)
        if (active_[m]) {
          saved_keys_.push_back(std::uint64_t{k} * ns + candidates_[m]);
          saved_history_.push_back(history_[m]);
        }
    relist(S, bodies, skin);
  }
  /// The same with the live contacts given, not taken from the list (whose sphere numbering a
  /// decomposition over ranks renumbers at a rebuild: mpi/distributed_simulation.hpp): `keys`
  /// plane * S.size() + sphere, ascending, each with its history.
  void rebuild(const SphereArrays& S, std::size_t bodies, double skin,
               std::vector<std::uint64_t> keys, std::vector<History> history) {
    saved_keys_ = std::move(keys);
    saved_history_ = std::move(history);
    relist(S, bodies, skin);
  }
  /// visit(plane, sphere, history) for each contact of the last evaluation, plane by plane,
  /// spheres ascending.
  template <class Visit>
  void for_each_live_key(Visit&& visit) const {
    for (std::size_t k = 0; k + 1 < offsets_.size(); ++k)
      for (std::size_t m = offsets_[k]; m < offsets_[k + 1]; ++m)
        if (active_[m]) visit(static_cast<std::uint32_t>(k), candidates_[m], history_[m]);
  }

  /// The per-candidate plane and the candidates of each body, from the candidate list (after a
  /// rebuild or a load).
  void regroup(const SphereArrays& S, std::size_t bodies) {
    const std::size_t nc = candidates_.size();
    plane_.resize(nc);
    for (std::size_t k = 0; k + 1 < offsets_.size(); ++k)
      for (std::size_t m = offsets_[k]; m < offsets_[k + 1]; ++m)
        plane_[m] = static_cast<std::uint32_t>(k);
    group_by(
        nc, bodies, [&](std::size_t m) { return S.owner[candidates_[m]]; }, body_first_,
        body_cands_, fill_);
    for (auto* v : {&piece_touching_, &touching_, &slot_of_}) v->resize(nc);
    for (auto* v : {&piece_was_, &was_}) v->resize(nc);
    chunk_touching_.resize(pieces() + 1);
  }

  std::size_t pieces() const { return (candidates_.size() + chunk - 1) / chunk; }

  /// Piece q of the touch test: which candidates touch their plane now.
  void touch_test(std::size_t q, const SphereArrays& S) {
    const std::size_t m0 = q * chunk;
    chunk_touching_[q + 1] = touch_piece(
        m0, std::min(candidates_.size(), m0 + chunk),
        [&](std::size_t m) {
          const std::uint32_t s = candidates_[m];
          const Plane& pl = planes_[plane_[m]];
          return pl.normal.x() * S.x[s] + pl.normal.y() * S.y[s] + pl.normal.z() * S.z[s] -
                     pl.offset <
                 S.radius[s];
        },
        active_.data(), piece_touching_.data() + m0, piece_was_.data() + m0);
  }
  /// Serial, after the touch test: the pieces' offsets and the touching count; scratch for the
  /// blocks of block_size contacts.
  std::size_t count(std::size_t block_size) {
    contacts_ = offsets_from_counts(chunk_touching_);
    const std::size_t blocks = (contacts_ + block_size - 1) / block_size;
    if (fastest_new_.size() < blocks) fastest_new_.resize(blocks);
    out_.reserve(contacts_);
    return contacts_;
  }
  /// Piece q's touching candidates moved to their places.
  void list_touching(std::size_t q) {
    const std::uint32_t k = chunk_touching_[q];
    place_touching(piece_touching_.data() + q * chunk, piece_was_.data() + q * chunk, k,
                   chunk_touching_[q + 1] - k, touching_.data(), was_.data(), slot_of_.data());
  }
  /// Wall contacts at the last evaluation.
  std::size_t contacts() const noexcept { return contacts_; }

  /// Block bi of the touching wall contacts through the prepared law on scratch blk;
  /// wall_pair(I) is body I's material pair with the walls (Block::material_pairs only).
  template <class Kernel, class Block, class WallPair>
  void block(std::size_t bi, std::size_t block_size, const SphereArrays& spheres,
             const BodyArrays& B, const Kernel& kernel, Block& blk, double dt,
             WallPair&& wall_pair) {
    const double* __restrict sx = spheres.x.data();
    const double* __restrict sy = spheres.y.data();
    const double* __restrict sz = spheres.z.data();
    const double* __restrict rad = spheres.radius.data();
    const std::uint32_t* __restrict own = spheres.owner.data();
    const std::uint32_t* __restrict cand = candidates_.data();
    const std::uint32_t* __restrict touch = touching_.data();
    const std::uint8_t* __restrict was = was_.data();
    History* __restrict hist = history_.data();
    Eigen::Vector3d* __restrict forces = force_.data();
    const std::size_t k0 = bi * block_size, size = std::min(block_size, contacts_ - k0);
    // Several materials: the lanes grouped by pair, lane q being touching entry k0 + lane_of[q].
    std::uint32_t lane_of[Block::material_pairs ? Block::capacity : 1],
        lane_touch[Block::material_pairs ? Block::capacity : 1];
    std::uint8_t lane_was[Block::material_pairs ? Block::capacity : 1];
    touch += k0;
    was += k0;
    if constexpr (Block::material_pairs)
      group_block(
          size, [&](std::size_t q) { return wall_pair(own[cand[touch[q]]]); }, lane_of, lane_touch,
          lane_was, touch, was);
    for (std::size_t q = 0; q < size; ++q) {
      const std::uint32_t m = touch[q], s = cand[m], I = own[s];
      const Plane& pl = planes_[plane_[m]];
      const double nx = pl.normal.x(), ny = pl.normal.y(), nz = pl.normal.z();
      const double overlap = rad[s] - (nx * sx[s] + ny * sy[s] + nz * sz[s] - pl.offset);
      const double to_contact = rad[s] - 0.5 * overlap;
      const double ax = sx[s] - B.x[I] - nx * to_contact, ay = sy[s] - B.y[I] - ny * to_contact,
                   az = sz[s] - B.z[I] - nz * to_contact;
      const double wx = B.owx[I], wy = B.owy[I], wz = B.owz[I];
      const double ux = B.vx[I] + (wy * az - wz * ay), uy = B.vy[I] + (wz * ax - wx * az),
                   uz = B.vz[I] + (wx * ay - wy * ax);
      blk.nx[q] = nx;
      blk.ny[q] = ny;
      blk.nz[q] = nz;
      blk.overlap[q] = overlap;
      blk.reff[q] = rad[s];
      blk.meff[q] = B.mass[I];
      blk.vx[q] = ux;
      blk.vy[q] = uy;
      blk.vz[q] = uz;
      blk.rix[q] = ax;
      blk.riy[q] = ay;
      blk.riz[q] = az;
      blk.approach[q] = -(ux * nx + uy * ny + uz * nz);
      if constexpr (Block::couples) {  // the wall does not turn
        blk.wix[q] = wx, blk.wiy[q] = wy, blk.wiz[q] = wz;
        blk.wjx[q] = 0.0, blk.wjy[q] = 0.0, blk.wjz[q] = 0.0;
      }
      blk.set_history(q, was[q] ? hist[m] : History{});
      if constexpr (Block::material_pairs) blk.pair[q] = wall_pair(I);
    }
    blk.evaluate(kernel, size, dt);
    blk.torques(size);
    fastest_new_[bi] = keep_block(
        blk, size, touch, was, [&](std::size_t q) { return &hist[touch[q]]; },
        [&](std::size_t q) { return forces[touch[q]].data(); }, out_,
        [&](std::size_t q) {
          if constexpr (Block::material_pairs)
            return k0 + lane_of[q];
          else
            return k0 + q;
        });
  }

  /// The blocks' fastest first impact [m/s].
  double fastest_first_impact(std::size_t block_size) const {
    return fastest_of(fastest_new_, (contacts_ + block_size - 1) / block_size);
  }

  /// Whether the contacts keep their energy terms (ContactOutputs::energies).
  void keep_energies(bool on) { out_.energies = on; }
  /// Body I adds its wall contacts, in list order (before its sphere contacts): their forces and
  /// torques to the body's, their energy terms to e, d and f [J] where Energies (where they are
  /// kept).
  template <bool Energies>
  void gather(std::size_t I, BodyArrays& B, double& e, double& d, double& f) const {
    for (std::uint32_t q = body_first_[I]; q < body_first_[I + 1]; ++q) {
      const std::uint32_t m = body_cands_[q];
      if (!active_[m]) continue;
      const std::uint32_t k = slot_of_[m];
      B.fx[I] += out_.fx[k];
      B.fy[I] += out_.fy[k];
      B.fz[I] += out_.fz[k];
      B.tx[I] += out_.tix[k];
      B.ty[I] += out_.tiy[k];
      B.tz[I] += out_.tiz[k];
      if constexpr (Energies) {
        e += out_.elastic[k];
        d += out_.damping[k];
        f += out_.friction[k];
      }
    }
  }

  /// visit(sphere, plane index, geometry, force) for each contact of the last evaluation, plane
  /// by plane, spheres ascending; the geometry from the current positions S.
  template <class Visit>
  void for_each(const SphereArrays& S, Visit&& visit) const {
    for (std::size_t k = 0; k < planes_.size(); ++k)
      for (std::size_t m = offsets_[k]; m < offsets_[k + 1]; ++m)
        if (active_[m]) {
          const std::uint32_t s = candidates_[m];
          const Plane& pl = planes_[k];
          const double overlap = S.radius[s] - pl.signed_distance(S.position(s));
          const ContactGeometry g{
              pl.normal, wall_contact_point(S.position(s), pl.normal, S.radius[s], overlap),
              overlap};
          visit(s, static_cast<std::uint32_t>(k), g, force_[m]);
        }
  }

  /// visit(sphere, plane, history, force) for each contact of the last evaluation, in the same
  /// order, its history and kept force writable (the stiff damping's solve adds to them).
  template <class Visit>
  void for_each_live(Visit&& visit) {
    for (std::size_t k = 0; k < planes_.size(); ++k)
      for (std::size_t m = offsets_[k]; m < offsets_[k + 1]; ++m)
        if (active_[m]) visit(candidates_[m], planes_[k], history_[m], force_[m]);
  }

  /// The stiff damping's solve (passes/stiff_damping.hpp) gets this evaluation's wall contacts
  /// (after the sphere pairs); wall_pair(I) is body I's material pair with the walls.
  template <class Solve, class Kernel, class WallPair>
  void add_to_solve(Solve& sd, const SphereArrays& S, const BodyArrays& B, const Kernel& kernel,
                    WallPair&& wall_pair, double dt) {
    for_each_live(
        [&](std::uint32_t s, const Plane& pl, const History& hist, const Eigen::Vector3d&) {
          const double overlap = S.radius[s] - pl.signed_distance(S.position(s));
          const std::uint32_t I = S.owner[s];
          const std::uint32_t pair = wall_pair(I);
          const auto [el, c] = kernel.elastic_and_damping(overlap, S.radius[s], B.mass[I], pair);
          const Eigen::Vector3d point =
              wall_contact_point(S.position(s), pl.normal, S.radius[s], overlap);
          sd.add(typename Solve::Contact{I, Solve::no_body, pl.normal, point - B.position(I),
                                         Eigen::Vector3d::Zero(), c, el, hist.damping * dt});
        });
  }
  /// Its impulses back, from the solve's contact k0 on: each wall contact's damping force in its
  /// history and its kept force.
  template <class Solve>
  void take_impulses(const Solve& sd, std::size_t k0, double dt) {
    std::size_t k = k0;
    for_each_live([&](std::uint32_t, const Plane& pl, History& h, Eigen::Vector3d& force) {
      const double f = sd.impulse(k++) / dt;
      h.damping = f;
      force += f * pl.normal;
    });
  }

  /// The state a checkpoint holds (the rest follows from it: regroup).
  template <class Archive>
  void checkpoint(Archive& a) {
    a.state("wall_candidates", candidates_);
    a.state("wall_offsets", offsets_);
    a.state("wall_history", history_);
    a.state("wall_active", active_);
    a.state("wall_force", force_);
  }
  template <class Archive>
  void checkpoint_count(Archive& a) {
    a.state("wall_contacts", contacts_);
  }

 private:
  /// The candidates of every plane for `skin`, and the saved contacts' histories in their places.
  void relist(const SphereArrays& S, std::size_t bodies, double skin) {
    const std::size_t ns = S.size(), np = planes_.size();
    candidates_.clear();
    offsets_.assign(1, 0);
    for (std::size_t k = 0; k < np; ++k) {
      const Plane& pl = planes_[k];
      for (std::size_t s = 0; s < ns; ++s)
        if (pl.signed_distance(S.position(s)) < S.radius[s] + skin)
          candidates_.push_back(static_cast<std::uint32_t>(s));
      offsets_.push_back(candidates_.size());
    }
    const std::size_t n = candidates_.size();
    history_.assign(n, History{});
    active_.assign(n, 0);
    force_.assign(n, Eigen::Vector3d::Zero());
    std::size_t q = 0;
    for (std::size_t k = 0; k < np; ++k)
      for (std::size_t m = offsets_[k]; m < offsets_[k + 1] && q < saved_keys_.size(); ++m) {
        const std::uint64_t key = std::uint64_t{k} * ns + candidates_[m];
        while (q < saved_keys_.size() && saved_keys_[q] < key) ++q;
        if (q < saved_keys_.size() && saved_keys_[q] == key) {
          history_[m] = saved_history_[q];
          active_[m] = 1;
          ++q;
        }
      }
    regroup(S, bodies);
  }

  std::vector<Plane> planes_;
  // The candidates of plane k: candidates_[offsets_[k] ... offsets_[k+1]), ascending. Memory goes
  // with the spheres near walls, not spheres x planes.
  std::vector<std::uint32_t> candidates_;
  std::vector<std::size_t> offsets_;
  std::vector<History> history_;        ///< [candidate]
  std::vector<std::uint8_t> active_;    ///< [candidate]
  std::vector<Eigen::Vector3d> force_;  ///< [candidate], where active [N]
  // Derived from the list (regroup), and scratch of each evaluation.
  std::vector<std::uint32_t> plane_;           ///< [candidate] its plane
  std::vector<std::uint32_t> body_first_;      ///< [body + 1] its candidates in body_cands_
  std::vector<std::uint32_t> body_cands_;      ///< candidates by body, ascending within a body
  std::vector<std::uint32_t> fill_;            ///< scratch of the grouping
  std::vector<std::uint32_t> chunk_touching_;  ///< touching candidates before each piece
  std::vector<std::uint32_t> piece_touching_;  ///< [candidate] scratch of the pieces
  std::vector<std::uint8_t> piece_was_;
  std::vector<std::uint32_t> touching_;    ///< the candidates that touch now, ascending
  std::vector<std::uint8_t> was_;          ///< whether each of them touched at the last evaluation
  std::vector<std::uint32_t> slot_of_;     ///< [candidate] its place in touching_, where touching
  std::vector<double> fastest_new_;        ///< [block] its fastest first impact [m/s]
  ContactOutputs out_;                     ///< [touching slot]
  std::vector<std::uint64_t> saved_keys_;  ///< plane * spheres + sphere of live contacts (rebuild)
  std::vector<History> saved_history_;
  std::size_t contacts_ = 0;
};

}  // namespace grains::detail
