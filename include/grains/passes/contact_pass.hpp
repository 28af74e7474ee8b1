#pragma once
// grains::detail::ContactPass: the sphere-sphere contacts of a step and the bookkeeping of the
// neighbour list they come from. grains::Simulation owns one when its pack names a contact law,
// hands it the pair list (the neighbour search's, or all pairs), the spheres and the bodies, and
// runs its parts in the order of the step (run_on_share, tally, gather_on_share):
//
//   touch_test (chunks of the list, the thread of each chunk's first body) -> count (serial) ->
//   list_touching (chunks) -> block_of (blocks of 64 through the law, the thread of each block's
//   first body) -> tally (serial) -> gather (each body, its thread).
//
// Each contact's history lives in contact order (entry k that of touching[k]; as columns where the
// law has lanes: HistoryStore), moved by the blocks into a second array from the last evaluation's
// (the place each contact had then, prev_slot, grows with k: both lists are in list order) and
// updated there by the law, the two swapped at the tally; its force
// is kept once, in the contact outputs. On a rebuild of the list, save_live() before and relist()
// after carry the history of every live contact over (both lists sorted by (i, j): one merge, no
// hashing). Deterministic by
// construction: each contact writes its own outputs; each body sums its contacts in list order (as
// sphere i's owner, then as sphere j's), and as sphere i's owner adds its contacts' energy terms,
// in list order, to its ledger (BodyArrays::contact_elastic and the rest). The result is the same
// to the bit for any number of threads. Its fields are public for the
// Simulation to read (for_each_contact, the step's pieces); only the pass writes them, the
// checkpoint included.
#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <grains/concepts/contact_law.hpp>
#include <grains/concepts/neighbor_search.hpp>
#include <grains/core/aligned_vector.hpp>
#include <grains/core/exact_sum.hpp>
#include <grains/core/parallel.hpp>
#include <grains/core/share_plan.hpp>
#include <grains/core/vectorize.hpp>
#include <grains/passes/contact_working_set.hpp>
#include <grains/passes/groups.hpp>
#include <grains/state/body_arrays.hpp>
#include <span>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

namespace grains::detail {

template <class Law>
struct ContactPass {
  using History = typename Law::History;
  using Kernel = decltype(prepared_kernel(std::declval<const Law&>()));
  using Block = ContactBlock<Kernel, History>;
  /// The law updates the histories where they lie, as columns (a lane kernel of one material);
  /// else each block moves its lanes' histories into its own columns or records and back.
  static constexpr bool in_place = Block::lane_kernel && !Block::material_pairs;
  using Histories = HistoryStore<History, Block::lane_kernel>;
  static constexpr std::size_t touch_chunk = 4096;  ///< listed pairs per piece of the touch test
  static constexpr std::size_t block_size = Block::capacity;
  Kernel kernel{};
  std::vector<SpherePair> own_pairs;  ///< all pairs, when the scene has no neighbour search
  std::vector<SpherePair> keys;       ///< the pair list the history belongs to
  Histories history;                  ///< [touching slot] at the last evaluation (after relist: the
                                      ///< carried contacts', in list order)
  Histories history_next;             ///< [touching slot] the blocks' scratch (swapped at tally)
  std::vector<std::uint8_t> active;
  AlignedVector<double> reach;           ///< r_i + r_j of each listed pair [m]
  AlignedVector<double> reff;            ///< R* = r_i r_j / (r_i + r_j) [m]
  AlignedVector<double> meff;            ///< m* = m_I m_J / (m_I + m_J) [kg]
  std::vector<BodyIndexPair> bodies_of;  ///< owners (I, J) of each listed pair
  std::vector<std::uint32_t>
      pair_of;  ///< material pair of each listed pair (grains::Materials only)
  std::vector<std::uint32_t> touching;   ///< list (or candidate) indices of this step's contacts
  std::vector<std::uint8_t> was_active;  ///< whether each of them touched at the last evaluation
  std::vector<std::uint32_t> slot_of;  ///< [pair] its place in touching (and history), where active
  std::vector<std::uint32_t> prev_slot;  ///< [touching slot] its place before, where it was active
  std::vector<std::uint32_t> piece_touching;  ///< [pair] scratch of the touch test's pieces
  std::vector<std::uint8_t> piece_was;        ///< [pair] likewise
  std::vector<std::uint32_t> chunk_touching;  ///< touching pairs before each touch-test piece
  std::vector<std::uint32_t> piece_count;     ///< [piece] its touching pairs, listed in its stretch
  std::vector<std::uint8_t> piece_new;  ///< [piece] its list may hold contacts new at its making
  /// [sphere] the path its centre travelled since the last full touch test [m] (touch_test)
  AlignedVector<double> path;
  AlignedVector<double> touch_limit_of;  ///< [pair] the paths' sum where it is next tested [m]
  bool full_test = true;                 ///< the next touch test tests every pair
  std::uint32_t since_full = 0;          ///< evaluations since the last full touch test
  /// Evaluations between full touch tests (a bound on the additions into each path).
  static constexpr std::uint32_t full_test_interval = 1024;
  std::vector<std::uint32_t>
      i_first;  ///< [body + 1] pairs whose sphere i it owns: a run of the list
  std::vector<std::uint32_t> j_first;  ///< [body + 1] its stretch of J's gather order
  std::vector<std::uint32_t> j_place;  ///< [pair] its place in J's gather order (by J, ascending)
  /// [place in J's gather order] body J's part of each listed pair: its contact's outputs where the
  /// pair touches, zeros where it does not (zeroed where a contact ends and when the list changes),
  /// so that J's gather reads one stream, in its own order, with no index or touch flag.
  AlignedVector<JOutput> j_out;
  std::vector<Block> block = std::vector<Block>(1);  ///< one per thread
  std::vector<double> fastest_new;                   ///< [block] its fastest first impact [m/s]
  ContactOutputs out;                                ///< [touching slot] of the sphere contacts
  std::vector<SpherePair> saved_keys;
  std::vector<History> saved_history;
  /// [pair] a checkpoint's history and force of each listed pair (zeros where not active): the
  /// layout of docs/checkpoint.md, made for a save and read back by a load (loaded()).
  std::vector<History> pair_history;
  std::vector<Eigen::Vector3d> pair_force;
  // The dissipation the bodies' ledgers do not hold: the stiff damping's work, one term per
  // step, as an exact sum (the same value whichever threads or ranks formed it). Friction's is
  // all in the ledgers.
  ExactSum damping;            ///< [J]
  double checked_speed = 0.0;  ///< impact speed the step was checked for [m/s]
  std::size_t contacts = 0;    ///< sphere-sphere contacts at the last force evaluation

  /// The law's prepared kernel (at initialize() and after a load).
  template <class L>
  void prepare_kernel(const L& law) {
    kernel = prepared_kernel(law);
  }
  /// The impact speed the step is checked for now [m/s].
  void set_checked_speed(double speed) { checked_speed = speed; }

  /// Serial, after the blocks of n touching contacts: check(their fastest first impact [m/s]).
  template <class Check>
  void tally(std::size_t n, Check&& check) {
    contacts = n;
    std::swap(history, history_next);  // the blocks' histories are now the last evaluation's
    check(fastest_of(fastest_new, (n + block_size - 1) / block_size));
  }
  /// Then the wall pass's blocks likewise.
  template <class Walls, class Check>
  void tally_walls(const Walls& walls, Check&& check) {
    check(walls.fastest_first_impact(block_size));
  }

  /// The touching and listed pairs each of nb bodies owns as sphere i's owner (the share plans).
  void owned_load(std::span<parallel::BodyLoad> load) const {
    const std::size_t nb = load.size();
    if (i_first.size() != nb + 1) return;
    if (active.size() >= i_first[nb])
      for (std::size_t b = 0; b < nb; ++b)
        for (std::uint32_t p = i_first[b]; p < i_first[b + 1]; ++p) load[b].touching += active[p];
    for (std::size_t b = 0; b < nb; ++b) load[b].listed += i_first[b + 1] - i_first[b];
  }

  /// The stiff damping's solve (passes/stiff_damping.hpp) gets this evaluation's contacts in
  /// list order: bodies, normal, arms, dashpot and elastic force at t + dt, the last impulse.
  template <class Solve>
  void add_to_solve(Solve& sd, std::span<const SpherePair> pairs, const SphereArrays& S,
                    const BodyArrays& B, double dt) const {
    for (std::size_t k = 0; k < contacts; ++k) {
      const std::uint32_t p = touching[k], a = pairs[p].i, b = pairs[p].j;
      const ContactGeometry g = sphere_pair_geometry(S, a, b);
      const std::uint32_t I = S.owner[a], J = S.owner[b];
      std::uint32_t pair = 0;
      if constexpr (Block::material_pairs) pair = pair_of[p];
      const auto [el, c] = kernel.elastic_and_damping(g.overlap, reff[p], meff[p], pair);
      sd.add(typename Solve::Contact{I, J, g.normal, g.point - B.position(I),
                                     g.point - B.position(J), c, el,
                                     history.template field<&History::damping>(k) * dt});
    }
  }
  /// Its impulses back (the solve's first `contacts`): each contact's damping force (impulse /
  /// dt) in its history (the next step's Coulomb limit) and its kept force; the work [J] into
  /// the tally.
  template <class Solve>
  void take_impulses(const Solve& sd, double dt, double work) {
    damping += work;
    for (std::size_t k = 0; k < contacts; ++k) {
      const double f = sd.impulse(k) / dt;
      history.template field<&History::damping>(k) = f;
      Eigen::Vector3d kept = kept_force(k);
      kept += f * sd.normal(k);
      out.fx[k] = kept.x();
      out.fy[k] = kept.y();
      out.fz[k] = kept.z();
    }
  }
  /// The force on sphere i's body of the contact in touching slot k at the last evaluation [N].
  Eigen::Vector3d kept_force(std::size_t k) const { return {out.fx[k], out.fy[k], out.fz[k]}; }

  /// The lists a checkpoint holds (the per-pair constants follow: pair_constants), and then,
  /// after the wall pass's lists, the tally and the count (docs/checkpoint.md).
  template <class Archive>
  void checkpoint_lists(Archive& a) {
    // The per-pair layout, made from the contacts (a load overwrites it, then loaded()).
    pair_history.assign(keys.size(), History{});
    pair_force.assign(keys.size(), Eigen::Vector3d::Zero());
    for (std::size_t k = 0; k < contacts; ++k) {
      pair_history[touching[k]] = history.get(k);
      pair_force[touching[k]] = kept_force(k);
    }
    a.state("own_pairs", own_pairs);
    a.state("keys", keys);
    a.state("history", pair_history);
    a.state("active", active);
    a.state("force", pair_force);
  }
  /// After a load (and pair_constants): the contacts in list order, their histories and kept
  /// forces, from the per-pair lists.
  void loaded() {
    std::size_t k = 0;
    std::vector<History> carried;
    out.reserve(contacts);
    for (std::size_t p = 0; p < keys.size(); ++p)
      if (active[p]) {
        if (k == contacts)
          throw std::invalid_argument(
              "grains::Simulation::load_checkpoint: more active contacts than the count saved");
        touching[k] = static_cast<std::uint32_t>(p);
        slot_of[p] = static_cast<std::uint32_t>(k);
        carried.push_back(pair_history[p]);
        out.fx[k] = pair_force[p].x();
        out.fy[k] = pair_force[p].y();
        out.fz[k] = pair_force[p].z();
        ++k;
      }
    contacts = k;
    history.assign(carried);
    pair_history = {};
    pair_force = {};
  }
  /// The dissipation apart from the bodies' ledgers (as its canonical list: the exact sum,
  /// whatever formed it), the checked speed and the count. A save puts the sum back from its
  /// list too: the same exact value.
  template <class Archive>
  void checkpoint_tally(Archive& a) {
    std::vector<double> d = damping.canonical();
    a.state("dissipated_damping", d);
    damping = ExactSum::from_terms(d);
    a.state("checked_speed", checked_speed);
    a.state("contacts", contacts);
  }

  /// The pass on this thread's share of a step's team (Schedule: detail::StepSchedule), with the
  /// wall pass's pieces beside its own where Walls: the touch tests (chunks of the list, the
  /// thread of each chunk's first body; the walls' pieces split evenly) -> count (serial) ->
  /// list_touching -> the blocks through the law (the thread of each block's first body).
  /// Returns the touching pairs n (then tally, then gather_on_share).
  template <bool Walls, class Schedule, class WallPass, class WallPair>
  std::size_t run_on_share(Schedule& schedule, std::span<const SpherePair> pairs,
                           const SphereArrays& S, const BodyArrays& B, double dt, WallPass& walls,
                           WallPair&& wall_pair) {
    const std::size_t nb = B.size();
    const auto chunk_of = [&](std::size_t b) { return first_chunk(b); };  // of its first pair
    schedule.for_owned(nb, chunk_of, [&](std::size_t q0, std::size_t q1, int) {
      for (std::size_t q = q0; q < q1; ++q) chunk_touching[q + 1] = touch_test(q, pairs, S);
    });
    if constexpr (Walls)
      Schedule::for_even_pieces(walls.pieces(), [&](std::size_t q) { walls.touch_test(q, S); });
    schedule.sync();
    schedule.once([&] {
      if constexpr (Walls) walls.count(block_size);
      count(schedule.threads());
    });
    const std::size_t n = chunk_touching[chunks(pairs.size())];
    schedule.for_owned(nb, chunk_of, [&](std::size_t q0, std::size_t q1, int) {
      for (std::size_t q = q0; q < q1; ++q) list_touching(q);
    });
    if constexpr (Walls)
      Schedule::for_even_pieces(walls.pieces(), [&](std::size_t q) { walls.list_touching(q); });
    schedule.sync();
    schedule.for_owned(
        nb, [&](std::size_t b) { return first_block(b, n); },  // of its first contact
        [&](std::size_t b0, std::size_t b1, int thread) {
          for (std::size_t bi = b0; bi < b1; ++bi)
            block_of(bi, n, block[static_cast<std::size_t>(thread)], pairs, S, B, dt);
        });
    if constexpr (Walls)
      Schedule::for_even_pieces(
          (walls.contacts() + block_size - 1) / block_size, [&](std::size_t bi) {
            walls.block(bi, block_size, S, B, kernel,
                        block[static_cast<std::size_t>(parallel::seat.thread)], dt, wall_pair);
          });
    return n;
  }
  /// Each body of this thread's share sums its wall contacts (where Walls), then its n sphere
  /// contacts, in list order.
  template <bool Walls, class Schedule, class WallPass>
  void gather_on_share(Schedule& schedule, std::size_t n, BodyArrays& B,
                       const WallPass& walls) const {
    std::size_t w = 0;
    if constexpr (Walls) w = walls.contacts();
    const auto on_share = [&]<bool Energies>(std::size_t b0, std::size_t b1) {
      gather<Energies>(b0, b1, n, B, [&](std::size_t I, double& e, double& d, double& f) {
        if constexpr (Walls) walls.template gather<Energies>(I, B, e, d, f);
      });
    };
    if (n + w > 0)
      schedule.for_shares(B.size(), [&](std::size_t b0, std::size_t b1, int) {
        if (out.energies)
          on_share.template operator()<true>(b0, b1);
        else
          on_share.template operator()<false>(b0, b1);
      });
    else if (out.energies)
      // No contact now: no elastic energy in any body's ledger (the dissipation stays).
      schedule.for_shares(B.size(), [&](std::size_t b0, std::size_t b1, int) {
        std::fill(B.contact_elastic.begin() + b0, B.contact_elastic.begin() + b1, 0.0);
      });
  }

  /// A scene without a neighbour search: every pair of spheres of different bodies, listed once
  /// (i < j, ascending), with no history.
  template <class PairOf>
  void list_all_pairs(const SphereArrays& spheres, const BodyArrays& bodies,
                      PairOf&& pair_of_bodies) {
    own_pairs.clear();
    for (std::size_t i = 0; i < spheres.size(); ++i)
      for (std::size_t j = i + 1; j < spheres.size(); ++j)
        if (spheres.owner[i] != spheres.owner[j])
          own_pairs.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)});
    keys = own_pairs;
    history.assign({});
    active.assign(own_pairs.size(), 0);
    pair_constants(spheres, bodies, pair_of_bodies);
  }

  /// Before the neighbour list is rebuilt: the live contacts' keys and histories.
  void save_live() {
    saved_keys.clear();
    saved_history.clear();
    for (std::size_t p = 0; p < keys.size(); ++p)
      if (active[p]) {
        saved_keys.push_back(keys[p]);
        saved_history.push_back(history.get(slot_of[p]));
      }
  }
  /// After: the new list, its constants, and each saved contact's history in its new place (a
  /// list not sorted by (i, j) is refused: the history could not be carried over).
  template <class PairOf>
  void relist(std::span<const SpherePair> pairs, const SphereArrays& spheres,
              const BodyArrays& bodies, PairOf&& pair_of_bodies) {
    keys.assign(pairs.begin(), pairs.end());
    std::vector<History> carried;
    active.assign(pairs.size(), 0);
    pair_constants(spheres, bodies, pair_of_bodies);
    std::size_t k = 0;
    for (std::size_t p = 0; p < pairs.size() && k < saved_keys.size(); ++p) {
      if (p > 0 && !key_less(pairs[p - 1], pairs[p]))
        throw std::logic_error(
            "grains::Simulation: the neighbour search returned a pair list not "
            "sorted by (i, j); contact history cannot be carried over");
      while (k < saved_keys.size() && key_less(saved_keys[k], pairs[p])) ++k;
      if (k < saved_keys.size() && saved_keys[k].i == pairs[p].i && saved_keys[k].j == pairs[p].j) {
        slot_of[p] = static_cast<std::uint32_t>(carried.size());  // the carried ones, in order
        carried.push_back(saved_history[k]);
        active[p] = 1;
        ++k;
      }
    }
    history.assign(carried);
    // A live contact the new list lacks would mean the list misses touching pairs.
  }
  static bool key_less(const SpherePair& a, const SpherePair& b) {
    return a.i < b.i || (a.i == b.i && a.j < b.j);
  }

  std::size_t chunks(std::size_t listed) const { return (listed + touch_chunk - 1) / touch_chunk; }
  /// Serial, before the touch test: room for the chunks' counts; a full test where one is due,
  /// the paths then restarted (tracked only while pairs are listed, and only for a caller that
  /// names the sphere count: its placement adds to them; without, every test is a full one).
  void prepare(std::size_t listed, std::size_t spheres = 0) {
    const std::size_t q = chunks(listed), tracked = listed > 0 ? spheres : 0;
    chunk_touching.resize(q + 1);
    if (piece_count.size() != q || path.size() != tracked || touch_limit_of.size() != listed ||
        tracked == 0)
      full_test = true;
    if (++since_full >= full_test_interval) full_test = true;
    if (!full_test) return;
    piece_count.assign(q, 0);
    piece_new.assign(q, 1);
    path.assign(tracked, 0.0);
    touch_limit_of.resize(listed);
    since_full = 0;
  }
  /// Serial, after the touch test: the chunks' offsets, the touching count, and scratch for its
  /// blocks on `threads` threads.
  std::size_t count(int threads) {
    full_test = false;
    const std::size_t n = offsets_from_counts(chunk_touching);
    if (block.size() < static_cast<std::size_t>(threads)) block.resize(threads);
    if (fastest_new.size() < (n + block_size - 1) / block_size)
      fastest_new.resize((n + block_size - 1) / block_size);
    out.reserve(n);
    history_next.reserve(n);
    return n;
  }
  /// The first touch-test chunk and the first block (of n touching) of body b's pairs: the list
  /// is sorted by sphere i, and the touching list keeps its order.
  std::size_t first_chunk(std::size_t b) const {
    return (i_first[b] + touch_chunk - 1) / touch_chunk;
  }
  std::size_t first_block(std::size_t b, std::size_t n) const {
    const std::uint32_t* t = touching.data();
    const auto k = static_cast<std::size_t>(std::lower_bound(t, t + n, i_first[b]) - t);
    return (k + block_size - 1) / block_size;
  }

  /// Block bi of the touching pairs (of n) through the law on scratch blk: gathers, law, torques,
  /// and each contact's outputs. Its own function (not a lambda) so that the pointers are
  /// restrict-qualified locals and the gathers vectorise as they did in one serial loop.
  void block_of(std::size_t bi, std::size_t n, Block& blk, std::span<const SpherePair> pairs,
                const SphereArrays& spheres, const BodyArrays& bodies, double dt) {
    auto& c = *this;
    constexpr std::size_t bs = Block::capacity;
    const double* __restrict sx = spheres.x.data();
    const double* __restrict sy = spheres.y.data();
    const double* __restrict sz = spheres.z.data();
    const double* __restrict reach = c.reach.data();
    const std::uint8_t* __restrict was = c.was_active.data() + bi * bs;  // [lane]
    const std::uint32_t* __restrict touch = c.touching.data();
    const double* __restrict rad = spheres.radius.data();
    const BodyIndexPair* __restrict owners = c.bodies_of.data();
    const BodyArrays& B = bodies;
    const std::uint32_t* __restrict prev = c.prev_slot.data();
    const std::size_t k0 = bi * bs, m = std::min(bs, n - k0);
    const std::uint32_t* __restrict tk = touch + k0;  // [lane] its pair
    const std::uint32_t* __restrict jplace = c.j_place.data();
    // Several materials: the lanes grouped by pair, lane k being touching entry k0 + lane_of[k].
    static_assert(bs <= 64);
    std::uint32_t lane_of[Block::material_pairs ? bs : 1], lane_tk[Block::material_pairs ? bs : 1];
    std::uint8_t lane_was[Block::material_pairs ? bs : 1];
    if constexpr (Block::material_pairs)
      group_block(
          m, [&](std::size_t k) { return c.pair_of[tk[k]]; }, lane_of, lane_tk, lane_was, tk, was);
    const auto slot = [&](std::size_t k) {  // lane k's touching entry
      if constexpr (Block::material_pairs)
        return k0 + lane_of[k];
      else
        return k0 + k;
    };
    // Gathers in three loops, each with few live pointers (one loop spilled them).
    for (std::size_t k = 0; k < m; ++k) {
      const std::uint32_t p = tk[k], a = pairs[p].i, b = pairs[p].j;
      blk.dx[k] = sx[a] - sx[b];
      blk.dy[k] = sy[a] - sy[b];
      blk.dz[k] = sz[a] - sz[b];
      blk.rix[k] = sx[b];
      blk.riy[k] = sy[b];
      blk.riz[k] = sz[b];
      blk.radius_b[k] = rad[b];
      blk.reach[k] = reach[p];
      blk.reff[k] = c.reff[p];
      blk.meff[k] = c.meff[p];
    }
    {
      const double* __restrict x = B.x.data();
      const double* __restrict y = B.y.data();
      const double* __restrict z = B.z.data();
      const double* __restrict vx = B.vx.data();
      const double* __restrict vy = B.vy.data();
      const double* __restrict vz = B.vz.data();
      for (std::size_t k = 0; k < m; ++k) {
        const auto [I, J] = owners[tk[k]];
        blk.rjx[k] = blk.rix[k] - x[J];
        blk.rjy[k] = blk.riy[k] - y[J];
        blk.rjz[k] = blk.riz[k] - z[J];
        blk.rix[k] -= x[I];
        blk.riy[k] -= y[I];
        blk.riz[k] -= z[I];
        blk.vx[k] = vx[I] - vx[J];
        blk.vy[k] = vy[I] - vy[J];
        blk.vz[k] = vz[I] - vz[J];
      }
    }
    {
      const double* __restrict wx = B.owx.data();
      const double* __restrict wy = B.owy.data();
      const double* __restrict wz = B.owz.data();
      for (std::size_t k = 0; k < m; ++k) {
        const std::uint32_t p = tk[k];
        const auto [I, J] = owners[p];
        blk.wix[k] = wx[I];
        blk.wiy[k] = wy[I];
        blk.wiz[k] = wz[I];
        blk.wjx[k] = wx[J];
        blk.wjy[k] = wy[J];
        blk.wjz[k] = wz[J];
      }
    }
    // The lanes' histories from the last evaluation's places (a new contact's zero): in place,
    // into the next evaluation's columns at the block's slots, a run of columns at once where
    // every lane touched before and their places follow on (most blocks: contacts begin and end
    // seldom, and each shifts the places after it by one); else into the block.
    double* next_columns = nullptr;
    std::size_t next_stride = 0;
    if constexpr (in_place) {
      const std::size_t so = c.history.stride, sn = c.history_next.stride;
      next_columns = c.history_next.data.data() + k0;
      next_stride = sn;
      const std::uint32_t* __restrict pv = prev + k0;
      bool run = true;
      for (std::size_t k = 0; k < m; ++k) run &= was[k] != 0;
      if (run && pv[m - 1] - pv[0] == m - 1) {
        const double* __restrict from = c.history.data.data() + pv[0];
        double* __restrict to = next_columns;
        for (std::size_t f = 0; f < Histories::fields; ++f)  // inline: a call a column cost more
          for (std::size_t k = 0; k < m; ++k) to[f * sn + k] = from[f * so + k];
      } else {
        for (std::size_t k = 0; k < m; ++k)
          c.history_next.set(k0 + k, was[k] ? c.history.get(pv[k]) : History{});
      }
    } else {
      for (std::size_t k = 0; k < m; ++k)
        blk.set_history(k, was[k] ? c.history.get(prev[slot(k)]) : History{});
    }
    if constexpr (Block::material_pairs)
      for (std::size_t k = 0; k < m; ++k) blk.pair[k] = c.pair_of[tk[k]];
    blk.sphere_geometry(m);
    blk.evaluate(c.kernel, m, dt, next_columns, next_stride);
    blk.torques(m);
    if constexpr (!in_place)
      for (std::size_t k = 0; k < m; ++k) {
        History h;
        blk.get_history(k, h);
        c.history_next.set(slot(k), h);
      }
    JOutput* __restrict j_out = c.j_out.data();
    c.fastest_new[bi] = keep_block(
        blk, m, tk, was, [](std::size_t) -> History* { return nullptr; },
        [](std::size_t) -> double* { return nullptr; }, c.out, slot,
        [&](std::size_t k, std::uint32_t p) {
          j_out[jplace[p]] = {blk.fx[k], blk.fy[k], blk.fz[k], blk.rjx[k], blk.rjy[k], blk.rjz[k]};
        });
  }

  /// Bodies [b0, b1) sum the outputs of their sphere contacts (sphere_contacts, pass 3): as the
  /// owner of sphere i, the run of the touching list its pairs make; as the owner of sphere j,
  /// the listed pairs that name it, ascending, from its stretch of j_out (one stream: a pair that
  /// does not touch adds the +0 of its zeroed entry; the sums start at +0, and adding a zero to
  /// them changes no bit, so the sums are those over the touching pairs alone).
  /// Where Energies, each body also adds its contacts' energy terms to its ledger.
  template <bool Energies, class Before>
  void gather(std::size_t b0, std::size_t b1, std::size_t n, BodyArrays& B, Before&& before) const {
    const auto& c = *this;
    const std::uint32_t* __restrict touch = c.touching.data();
    const std::uint32_t* __restrict ifirst = c.i_first.data();
    const std::uint32_t* __restrict jfirst = c.j_first.data();
    const double* __restrict ofx = c.out.fx.data();
    const double* __restrict ofy = c.out.fy.data();
    const double* __restrict ofz = c.out.fz.data();
    const double* __restrict tix = c.out.tix.data();
    const double* __restrict tiy = c.out.tiy.data();
    const double* __restrict tiz = c.out.tiz.data();
    const JOutput* __restrict jout = c.j_out.data();
    const double* __restrict oel = c.out.elastic.data();
    const double* __restrict odm = c.out.damping.data();
    const double* __restrict ofr = c.out.friction.data();
    double* __restrict el = B.contact_elastic.data();
    double* __restrict dm = B.contact_damping.data();
    double* __restrict fr = B.contact_friction.data();
    double* __restrict fx = B.fx.data();
    double* __restrict fy = B.fy.data();
    double* __restrict fz = B.fz.data();
    double* __restrict tx = B.tx.data();
    double* __restrict ty = B.ty.data();
    double* __restrict tz = B.tz.data();
    // The first touching contact of body b0's run.
    std::size_t k =
        static_cast<std::size_t>(std::lower_bound(touch, touch + n, ifirst[b0]) - touch);
    for (std::size_t I = b0; I < b1; ++I) {
      double e = 0.0, d = 0.0, f = 0.0;  // the step's energy terms of its contacts [J]
      before(I, e, d, f);                // the body's wall contacts first
      double ax = 0.0, ay = 0.0, az = 0.0, bx = 0.0, by = 0.0, bz = 0.0;
      for (const std::uint32_t end = ifirst[I + 1]; k < n && touch[k] < end; ++k) {
        ax += ofx[k];
        ay += ofy[k];
        az += ofz[k];
        bx += tix[k];
        by += tiy[k];
        bz += tiz[k];
        if constexpr (Energies) {
          e += oel[k];
          d += odm[k];
          f += ofr[k];
        }
      }
      if constexpr (Energies) {
        el[I] = e;
        dm[I] += d;
        fr[I] += f;
      }
      for (std::uint32_t q = jfirst[I]; q < jfirst[I + 1]; ++q) {
        const JOutput& o = jout[q];
        ax -= o.fx;
        ay -= o.fy;
        az -= o.fz;
        bx += o.tx;
        by += o.ty;
        bz += o.tz;
      }
      fx[I] += ax;
      fy[I] += ay;
      fz[I] += az;
      tx[I] += bx;
      ty[I] += by;
      tz[I] += bz;
    }
  }

  /// Piece q of the touch test over the listed pairs [q * chunk, ...) (of np): which touch now,
  /// and the piece's touching pairs (with whether each touched before) listed in the piece's own
  /// stretch of the scratch lists, kept from step to step; a contact that ends zeroes its entry of
  /// j_out. Returns how many touch.
  ///
  /// The touch bound: a pair is tested only where its touch state may have changed since its last
  /// test. Each sphere's path P_s (the sum of the L1 norms of its moves since the last full test,
  /// added by the placement as it writes the centres the test reads) bounds the sphere's
  /// displacement since any earlier time by the growth of P_s (the triangle inequality; the L1
  /// norm is at least the length). So the centre distance d of a pair (a, b) changes by at most the
  /// growth of P_a + P_b (|d(t) - d(t0)| <= |x_a(t) - x_a(t0)| + |x_b(t) - x_b(t0)|), and while
  /// P_a + P_b stays below the limit set at the last test (the sum then, plus the gap
  /// |d - (r_a + r_b)| then, less a margin: touch_limit) the pair is on the side of r_a + r_b it
  /// was, by more than the margin less the rounding. The rounding of everything the argument uses
  /// (the test's own d^2 and (r_a + r_b)^2, the gap's root and difference, each move's three
  /// differences and two sums, the at most full_test_interval additions into P_s since it was zero,
  /// the limit's sums) is each within a few ulps of a length at most r_a + r_b + d + P_a + P_b:
  /// together under 2^-40 of that, while the margin is 2^-26 of it. So the floating-point test
  /// (d^2 < (r_a + r_b)^2 as computed) would give now what it gave then, and skipping it changes
  /// no bit; a gap within the margin (a pair the test could not place for certain) sets a limit
  /// below the sum, and the pair is tested at its next step. Every pair is tested (a full test)
  /// after the list changes or a load, where the paths are not the spheres', and every
  /// full_test_interval evaluations (then each P_s restarts at zero).
  std::uint32_t touch_test(std::size_t q, std::span<const SpherePair> pairs,
                           const SphereArrays& spheres) {
    auto& c = *this;
    constexpr std::size_t chunk = touch_chunk;
    const std::size_t np = pairs.size();
    const double* __restrict sx = spheres.x.data();
    const double* __restrict sy = spheres.y.data();
    const double* __restrict sz = spheres.z.data();
    const double* __restrict reach = c.reach.data();
    const double* __restrict path = c.path.data();
    double* __restrict limit = c.touch_limit_of.data();
    std::uint8_t* __restrict act = c.active.data();
    const std::uint32_t* __restrict jplace = c.j_place.data();
    JOutput* __restrict jout = c.j_out.data();
    const std::size_t p0 = q * chunk, p1 = std::min(np, p0 + chunk);
    std::uint32_t* __restrict list = c.piece_touching.data() + p0;
    std::uint8_t* __restrict was = c.piece_was.data() + p0;
    const bool tracking = !c.path.empty();  // else every test is a full one
    // Pair p's test now (the expression every touch test of the pass uses), its limit renewed.
    const auto touches = [&](std::size_t p) {
      const std::uint32_t a = pairs[p].i, b = pairs[p].j;
      const double dx = sx[a] - sx[b], dy = sy[a] - sy[b], dz = sz[a] - sz[b];
      const double d2 = dx * dx + dy * dy + dz * dz;
      const bool t = d2 < reach[p] * reach[p];
      if (tracking) limit[p] = touch_limit(path[a] + path[b], std::sqrt(d2), reach[p]);
      return t;
    };
    std::uint32_t& count = c.piece_count[q];
    if (c.full_test) {  // branch-free over every pair, the list written anew
      count = touch_piece(
          p0, p1,
          [&](std::size_t p) {
            const bool t = touches(p);
            if (act[p] > static_cast<std::uint8_t>(t)) jout[jplace[p]] = JOutput{};
            return t;
          },
          act, list, was);
      c.piece_new[q] = 1;
      return count;
    }
    // The pairs due, their centres prefetched (out of the caches each test would wait on them),
    // then tested; a change of state marked in act (bit 1) until the list is made anew.
    std::uint32_t due[chunk];
    std::size_t n_due = 0;
    for (std::size_t p = p0; p < p1; ++p) {
      const std::uint32_t a = pairs[p].i, b = pairs[p].j;
      if (path[a] + path[b] < limit[p]) continue;
      due[n_due++] = static_cast<std::uint32_t>(p);
      for (const double* x : {sx + a, sy + a, sz + a, sx + b, sy + b, sz + b}) prefetch(x);
    }
    bool changed = false;
    for (std::size_t k = 0; k < n_due; ++k) {
      const std::size_t p = due[k];
      const std::uint8_t t = touches(p);
      if (t == act[p]) continue;
      changed = true;
      if (t == 0) jout[jplace[p]] = JOutput{};
      act[p] = static_cast<std::uint8_t>(t | 2u);
    }
    if (changed) {  // the touching pairs listed anew (branch-free), act back to 0 or 1
      std::uint32_t n = 0;
      for (std::size_t p = p0; p < p1; ++p) {
        const std::uint8_t a = act[p];
        list[n] = static_cast<std::uint32_t>(p);
        was[n] = a == 1;
        act[p] = a & 1u;
        n += a & 1u;
      }
      count = n;
      c.piece_new[q] = 1;
    } else if (c.piece_new[q]) {  // the same list; the contacts new at its last making are not now
      std::fill(was, was + count, std::uint8_t{1});
      c.piece_new[q] = 0;
    }
    return count;
  }
  /// The sum of the paths of a pair's spheres below which its touch state cannot have changed
  /// since a test that found centre distance d (reach r_a + r_b, the paths' sum then P: see
  /// touch_test) [m].
  static double touch_limit(double P, double d, double reach) {
    return P + std::abs(d - reach) - 0x1p-26 * (reach + d + P);
  }
  /// Piece q's touching pairs moved to their places from k on, and each one's place noted.
  void list_touching(std::size_t q) {
    auto& c = *this;
    constexpr std::size_t chunk = touch_chunk;
    const std::uint32_t k = c.chunk_touching[q], count = c.chunk_touching[q + 1] - k;
    place_touching(c.piece_touching.data() + q * chunk, c.piece_was.data() + q * chunk, k, count,
                   c.touching.data(), c.was_active.data(), c.slot_of.data(), c.prev_slot.data());
  }

  /// What the contact pass needs of each listed pair and never changes while it is listed.
  template <class PairOf>
  void pair_constants(const SphereArrays& spheres, const BodyArrays& bodies,
                      PairOf&& pair_of_bodies) {
    auto& c = *this;
    const std::size_t n = c.keys.size();
    c.reach.resize(n);
    c.reff.resize(n);
    c.meff.resize(n);
    c.bodies_of.resize(n);
    if constexpr (Block::material_pairs) c.pair_of.resize(n);
    for (std::size_t p = 0; p < n; ++p) {
      const std::uint32_t a = c.keys[p].i, b = c.keys[p].j;
      const double ra = spheres.radius[a], rb = spheres.radius[b];
      const std::uint32_t I = spheres.owner[a], J = spheres.owner[b];
      c.reach[p] = ra + rb;
      c.reff[p] = ra * rb / (ra + rb);
      c.meff[p] = 1.0 / (bodies.inv_mass[I] + bodies.inv_mass[J]);
      c.bodies_of[p] = {I, J};
      if constexpr (Block::material_pairs) c.pair_of[p] = pair_of_bodies(I, J);
    }
    for (auto* v : {&c.touching, &c.slot_of, &c.prev_slot, &c.piece_touching})
      if (v->size() < n) v->resize(n);
    for (auto* v : {&c.was_active, &c.piece_was})
      if (v->size() < n) v->resize(n);
    const std::size_t nb = bodies.size();
    runs_of(
        n, nb, [&](std::size_t p) { return c.bodies_of[p].i; }, c.i_first);
    std::vector<std::uint32_t> j_pairs, j_fill;  // J's gather order: only its inverse is kept
    group_by(
        n, nb, [&](std::size_t p) { return c.bodies_of[p].j; }, c.j_first, j_pairs, j_fill);
    c.j_place.resize(n);
    for (std::size_t q = 0; q < n; ++q) c.j_place[j_pairs[q]] = static_cast<std::uint32_t>(q);
    c.j_out.assign(n, JOutput{});  // the pairs that touch write theirs before any gather
    c.full_test = true;            // a new list, or a load: every pair tested anew
  }

  /// visit(sphere i, sphere j, force) for each contact of the last evaluation, in list order.
  template <class Visit>
  void for_each(std::span<const SpherePair> pairs, const SphereArrays& S, Visit&& visit) const {
    for (std::size_t k = 0; k < contacts; ++k) {
      const std::uint32_t p = touching[k];
      visit(pairs[p].i, pairs[p].j, sphere_pair_geometry(S, pairs[p].i, pairs[p].j), kept_force(k));
    }
  }
};

/// At initialize(): spheres of two bodies may not overlap; with accept_overlaps they may, but
/// not at one point (centre distance within 1e-9 of the sum of radii of zero): no contact normal
/// exists there. user_body(s) and user_sphere(s) name sphere s's body and itself as the user
/// numbered them.
template <class UserBody, class UserSphere>
void check_initial_overlaps(std::span<const SpherePair> pairs, const SphereArrays& spheres,
                            bool accept_overlaps, UserBody&& user_body, UserSphere&& user_sphere) {
  constexpr double coincident = 1e-9;  // of the sum of radii
  for (const SpherePair& p : pairs) {
    const double d = (spheres.position(p.i) - spheres.position(p.j)).norm();
    const double r = spheres.radius[p.i] + spheres.radius[p.j];
    const bool at_one_point = d <= coincident * r;
    if (d < r && (!accept_overlaps || at_one_point)) {
      std::ostringstream os;
      os.precision(6);
      auto u = user_body(p.i), w = user_body(p.j);
      if (w < u) std::swap(u, w);
      os << "grains::Simulation::initialize: particles " << u << " and " << w
         << (at_one_point ? " have coincident primary spheres "
                          : " overlap at the start (primary spheres ")
         << user_sphere(p.i) << " and " << user_sphere(p.j) << ": centre distance " << d << " m";
      if (at_one_point)
        os << ", sum of radii " << r
           << " m): no contact normal exists there; move one (accept_initial_overlaps "
              "takes overlaps, not spheres at one point)";
      else
        os << " < sum of radii " << r << " m); place particles without overlap";
      throw std::invalid_argument(os.str());
    }
  }
}

}  // namespace grains::detail
