#pragma once
// The contact passes' working set (passes/contact_pass.hpp, passes/wall_pass.hpp): one block of
// touching contacts as lanes (structure of arrays), small enough to stay in the L1 cache, reused
// every step (no allocation per contact or step), and what the passes share around it.
//
// A pass over contacts runs, per block: gather (body and sphere state by index, the history of
// each contact into columns, unless they lie in columns already: HistoryStore), geometry in SIMD
// lanes, the law in SIMD lanes
// (ContactLaw's lane-wise kernel, or its force() contact by contact when it offers none), then a
// scatter in the contacts' list order (history back, forces and torques onto the bodies, energy
// sums), so the result does not depend on the block or lane width. Around the block: the
// geometry of a contact for ContactView, the per-contact outputs the bodies gather, the
// branch-free touch test and its placing, and keeping a block's lanes after the law (history,
// force, outputs, energies).
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <grains/concepts/contact_law.hpp>
#include <grains/core/aligned_vector.hpp>
#include <grains/core/simd.hpp>
#include <grains/core/vectorize.hpp>
#include <grains/state/body_arrays.hpp>
#include <span>
#include <vector>

namespace grains::detail {

/// Where two primary spheres touch, for d = x_a - x_b (|d| < r_a + r_b = reach): the unit normal
/// from b to a, the overlap [m] and the distance from b's centre along the normal to the contact
/// point in the middle of the overlap [m]. One formula for the step's lanes (V = simd::Double)
/// and for single contacts (V = double).
template <class V>
struct PairGeometry {
  V nx, ny, nz, overlap, to_contact;
};
template <class V>
[[gnu::always_inline]] inline PairGeometry<V> pair_geometry(const V& dx, const V& dy, const V& dz,
                                                            const V& reach, const V& radius_b) {
  const V dist = simd::sqrt(dx * dx + dy * dy + dz * dz);
  const V inv = 1.0 / dist;
  const V ov = reach - dist;
  return {dx * inv, dy * inv, dz * inv, ov, V(radius_b - 0.5 * ov)};
}

/// The histories of a pass's contacts in contact order (entry k that of touching contact k).
/// Columns (a lane kernel's History, doubles only): field f of entry k at data[f * stride + k],
/// so that the law reads and writes a block's histories where they lie (no transposition into
/// the block and back); the stride is not a multiple of 512 bytes (ContactBlock::stride's reason).
/// Otherwise one History per entry. reserve(n) makes room for n entries and keeps the contents
/// only where it does not grow (the blocks write every entry they use).
template <class History, bool Columns = false>
struct HistoryStore {
  std::vector<History> entries;
  std::size_t size() const { return entries.size(); }
  History get(std::size_t k) const { return entries[k]; }
  void set(std::size_t k, const History& h) { entries[k] = h; }
  void assign(const std::vector<History>& h) { entries = h; }
  void reserve(std::size_t n) {
    if (entries.size() < n) entries.resize(n);
  }
  template <auto Field>
  double& field(std::size_t k) {
    return entries[k].*Field;
  }
  template <auto Field>
  double field(std::size_t k) const {
    return entries[k].*Field;
  }
};
template <class History>
struct HistoryStore<History, true> {
  static constexpr std::size_t fields = sizeof(History) / sizeof(double);
  AlignedVector<double> data;
  std::size_t stride = 0;  ///< entries of room, and the distance between columns
  std::size_t size() const { return stride; }
  History get(std::size_t k) const {
    std::array<double, fields> f;
    for (std::size_t i = 0; i < fields; ++i) f[i] = data[i * stride + k];
    return std::bit_cast<History>(f);
  }
  void set(std::size_t k, const History& h) {
    const auto f = std::bit_cast<std::array<double, fields>>(h);
    for (std::size_t i = 0; i < fields; ++i) data[i * stride + k] = f[i];
  }
  void assign(const std::vector<History>& h) {
    reserve(h.size());
    for (std::size_t k = 0; k < h.size(); ++k) set(k, h[k]);
  }
  void reserve(std::size_t n) {
    if (n <= stride) return;
    stride = (n + n / 8 + 511) / 512 * 512 + 72;  // room to grow; 72 doubles past 4 KiB
    data.assign(fields * stride, 0.0);
  }
  template <auto Field>
  double& field(std::size_t k) {
    return data[history_field_index(Field) * stride + k];
  }
  template <auto Field>
  double field(std::size_t k) const {
    return data[history_field_index(Field) * stride + k];
  }
};

template <class Kernel, class History>
struct ContactBlock {
  static constexpr std::size_t capacity =
      64;  ///< contacts per block (a multiple of any lane width)
  /// The law evaluates lanes (and the history is kept as columns) or one contact at a time.
  static constexpr bool lane_kernel = LaneContactKernel<Kernel, History>;
  static constexpr std::size_t fields = lane_kernel ? sizeof(History) / sizeof(double) : 0;
  /// The law has several materials (grains::Materials): each contact carries its pair's index.
  static constexpr bool material_pairs = MaterialPairKernel<Kernel>;
  /// The law applies couples (CoupleKernel): the angular velocities go to it and its couples
  /// are added to the torques. Otherwise none of that code exists.
  static constexpr bool couples = CoupleKernel<Kernel>;

  // Gathered state [m]. Sphere pairs: d = x_a - x_b, arms start as x_b - X_I and x_b - X_J and
  // become the contact point's arms (then the torques [N m]); `reach` is r_a + r_b, `radius_b` r_b.
  alignas(64) double dx[capacity], dy[capacity], dz[capacity];
  alignas(64) double reach[capacity], radius_b[capacity];
  alignas(64) double wix[capacity], wiy[capacity],
      wiz[capacity];  ///< world omega of body I [rad/s]
  alignas(64) double wjx[capacity], wjy[capacity], wjz[capacity];  ///< of body J [rad/s]
  // Contact lanes (ContactLanes points into these).
  alignas(64) double nx[capacity], ny[capacity], nz[capacity];
  alignas(64) double overlap[capacity], reff[capacity], meff[capacity];
  alignas(64) double vx[capacity], vy[capacity], vz[capacity];  ///< relative velocity [m/s]
  alignas(64) double fx[capacity], fy[capacity], fz[capacity];  ///< force on I [N]
  alignas(64) double elastic[capacity], damping[capacity], friction[capacity];  ///< [J]
  alignas(64) double approach[capacity];  ///< -v . n, > 0 approaching [m/s]
  alignas(64) double rix[capacity], riy[capacity], riz[capacity];  ///< contact point - X_I [m]
  alignas(64) double rjx[capacity], rjy[capacity], rjz[capacity];  ///< contact point - X_J [m]
  // The histories of the block: columns (field f of contact k at columns[f * stride + k]) for
  // a lane kernel, else one History per contact. The stride is not a multiple of 512 bytes: at
  // 64 doubles the ten stores of one history alias in the store buffer's 4 KiB address check with
  // the loads around them (the transposition then cost more than the law:
  // docs/history/performance.md).
  static constexpr std::size_t stride = capacity + 8;
  alignas(64) double columns[lane_kernel ? fields * stride : 1];
  History history[lane_kernel ? 1 : capacity];
  // Last, so that a law of one material keeps the layout above (the stride's reason) unchanged.
  std::uint32_t pair[material_pairs ? capacity : 1];  ///< ContactPoint::pair, where material_pairs
  alignas(64) double mx[couples ? capacity : 1], my[couples ? capacity : 1],
      mz[couples ? capacity : 1];  ///< couple on I [N m], where couples

  void set_history(std::size_t k, const History& h) {
    if constexpr (lane_kernel) {
      const auto* bytes = reinterpret_cast<const unsigned char*>(&h);
      for (std::size_t f = 0; f < fields; ++f)
        std::memcpy(&columns[f * stride + k], bytes + f * sizeof(double), sizeof(double));
    } else {
      history[k] = h;
    }
  }
  void get_history(std::size_t k, History& h) const {
    if constexpr (lane_kernel) {
      auto* bytes = reinterpret_cast<unsigned char*>(&h);
      for (std::size_t f = 0; f < fields; ++f)
        std::memcpy(bytes + f * sizeof(double), &columns[f * stride + k], sizeof(double));
    } else {
      h = history[k];
    }
  }

  /// The block's lanes, the histories in `cols` (stride `cols_stride`) where not null, else in
  /// the block's columns.
  ContactLanes lanes(std::size_t n, double* cols = nullptr, std::size_t cols_stride = 0) {
    ContactLanes c{n,
                   nx,
                   ny,
                   nz,
                   overlap,
                   reff,
                   meff,
                   vx,
                   vy,
                   vz,
                   fx,
                   fy,
                   fz,
                   elastic,
                   damping,
                   friction,
                   cols != nullptr ? cols : columns,
                   cols != nullptr ? cols_stride : stride,
                   material_pairs ? pair : nullptr};
    if constexpr (couples) {
      c.wix = wix, c.wiy = wiy, c.wiz = wiz, c.wjx = wjx, c.wjy = wjy, c.wjz = wjz;
      c.mx = mx, c.my = my, c.mz = mz;
    }
    return c;
  }

  /// Sphere-pair geometry of lanes k ...: the normal from b to a, the overlap, the contact point
  /// in the middle of the overlap (its arms from both centres of mass) and the relative velocity
  /// of the bodies there; dv = v_I - v_J is in vx, vy, vz on entry.
  template <class V>
  [[gnu::always_inline]] inline void sphere_geometry(std::size_t k) {
    using simd::load, simd::store;
    const PairGeometry<V> g = pair_geometry<V>(load<V>(dx + k), load<V>(dy + k), load<V>(dz + k),
                                               load<V>(reach + k), load<V>(radius_b + k));
    const V n_x = g.nx, n_y = g.ny, n_z = g.nz, ov = g.overlap, t = g.to_contact;
    const V ax = load<V>(rix + k) + n_x * t, ay = load<V>(riy + k) + n_y * t,
            az = load<V>(riz + k) + n_z * t;
    const V bx = load<V>(rjx + k) + n_x * t, by = load<V>(rjy + k) + n_y * t,
            bz = load<V>(rjz + k) + n_z * t;
    const V ix = load<V>(wix + k), iy = load<V>(wiy + k), iz = load<V>(wiz + k);
    const V jx = load<V>(wjx + k), jy = load<V>(wjy + k), jz = load<V>(wjz + k);
    const V ux = load<V>(vx + k) + (iy * az - iz * ay) - (jy * bz - jz * by);
    const V uy = load<V>(vy + k) + (iz * ax - ix * az) - (jz * bx - jx * bz);
    const V uz = load<V>(vz + k) + (ix * ay - iy * ax) - (jx * by - jy * bx);
    store(nx + k, n_x);
    store(ny + k, n_y);
    store(nz + k, n_z);
    store(overlap + k, ov);
    store(rix + k, ax);
    store(riy + k, ay);
    store(riz + k, az);
    store(rjx + k, bx);
    store(rjy + k, by);
    store(rjz + k, bz);
    store(vx + k, ux);
    store(vy + k, uy);
    store(vz + k, uz);
    store(approach + k, V(-(ux * n_x + uy * n_y + uz * n_z)));
  }

  GRAINS_NOINLINE void sphere_geometry(std::size_t n) {
    simd::by_registers(n, [this]<class V>(std::size_t k) { this->template sphere_geometry<V>(k); });
  }

  /// Torques of lanes k ...: the arms become r_i x f and -(r_j x f) [N m], plus the couple M on I
  /// and -M on J where the law applies couples (for a wall contact the second pair of arms is
  /// unused).
  template <class V>
  [[gnu::always_inline]] inline void torques(std::size_t k) {
    using simd::load, simd::store;
    const V f_x = load<V>(fx + k), f_y = load<V>(fy + k), f_z = load<V>(fz + k);
    const V ax = load<V>(rix + k), ay = load<V>(riy + k), az = load<V>(riz + k);
    const V bx = load<V>(rjx + k), by = load<V>(rjy + k), bz = load<V>(rjz + k);
    if constexpr (couples) {
      const V m_x = load<V>(mx + k), m_y = load<V>(my + k), m_z = load<V>(mz + k);
      store(rix + k, V(ay * f_z - az * f_y + m_x));
      store(riy + k, V(az * f_x - ax * f_z + m_y));
      store(riz + k, V(ax * f_y - ay * f_x + m_z));
      store(rjx + k, V(bz * f_y - by * f_z - m_x));
      store(rjy + k, V(bx * f_z - bz * f_x - m_y));
      store(rjz + k, V(by * f_x - bx * f_y - m_z));
    } else {
      store(rix + k, V(ay * f_z - az * f_y));
      store(riy + k, V(az * f_x - ax * f_z));
      store(riz + k, V(ax * f_y - ay * f_x));
      store(rjx + k, V(bz * f_y - by * f_z));
      store(rjy + k, V(bx * f_z - bz * f_x));
      store(rjz + k, V(by * f_x - bx * f_y));
    }
  }

  GRAINS_NOINLINE void torques(std::size_t n) {
    simd::by_registers(n, [this]<class V>(std::size_t k) { this->template torques<V>(k); });
  }

  /// The law over lanes 0 ... n-1: its lane-wise kernel (the histories in cols, stride
  /// cols_stride, where not null: lane k's at cols[f * cols_stride + k]), else force() contact by
  /// contact.
  GRAINS_NOINLINE void evaluate(const Kernel& kernel, std::size_t n, double dt,
                                double* cols = nullptr, std::size_t cols_stride = 0) {
    if constexpr (lane_kernel) {
      kernel.force_lanes(lanes(n, cols, cols_stride), dt);
    } else {
      static_assert(!couples, "a law that applies couples needs its lane kernel (force_lanes)");
      for (std::size_t k = 0; k < n; ++k) {
        const ContactPoint p{Eigen::Vector3d(nx[k], ny[k], nz[k]),
                             overlap[k],
                             reff[k],
                             meff[k],
                             Eigen::Vector3d(vx[k], vy[k], vz[k]),
                             material_pairs ? pair[k] : 0u};
        const ContactForce f = kernel.force(p, history[k], dt);
        fx[k] = f.force.x();
        fy[k] = f.force.y();
        fz[k] = f.force.z();
        elastic[k] = f.elastic_energy;
        damping[k] = f.damping_dissipated;
        friction[k] = f.friction_dissipated;
      }
    }
  }
};

/// Where two primary spheres touch (ContactView): the normal, the contact point and the overlap
/// by the step's own formula (pair_geometry), from the sphere positions.
struct ContactGeometry {
  Eigen::Vector3d normal;
  Eigen::Vector3d point;
  double overlap;
};
inline ContactGeometry sphere_pair_geometry(const SphereArrays& s, std::uint32_t a,
                                            std::uint32_t b) {
  using V = simd::Double;  // the step's lanes' path, so that the view has the step's bits
  const PairGeometry<V> g =
      pair_geometry<V>(V(s.x[a] - s.x[b]), V(s.y[a] - s.y[b]), V(s.z[a] - s.z[b]),
                       V(s.radius[a] + s.radius[b]), V(s.radius[b]));
  const Eigen::Vector3d n(simd::first(g.nx), simd::first(g.ny), simd::first(g.nz));
  return {n, s.position(b) + n * simd::first(g.to_contact), simd::first(g.overlap)};
}
/// The contact point of a sphere (centre x, radius r) overlapping a plane with inward normal n.
[[gnu::always_inline]] inline Eigen::Vector3d wall_contact_point(const Eigen::Vector3d& x,
                                                                 const Eigen::Vector3d& n, double r,
                                                                 double overlap) {
  return x - n * (r - 0.5 * overlap);
}

/// What each evaluated contact leaves for its body I's gather, per touching contact: the force on
/// body I [N] and the torque on I about its centre [N m], world frame (in contact order, which is
/// that body's order: the gather reads them as one stream).
struct ContactOutputs {
  AlignedVector<double> fx, fy, fz, tix, tiy, tiz;
  /// The step's energy terms: stored now, dissipated by the normal damping and by friction [J]
  /// (the owner of sphere i adds them to its ledger, BodyArrays::contact_elastic and the rest).
  AlignedVector<double> elastic, damping, friction;
  /// Whether the energy terms are kept (RunSettings::energy_tracking); without, their columns
  /// stay empty and neither the contacts nor the gathers touch them.
  bool energies = true;
  void reserve(std::size_t n) {
    if (fx.size() < n)
      for (auto* a : {&fx, &fy, &fz, &tix, &tiy, &tiz}) a->resize(n);
    if (energies && elastic.size() < n)
      for (auto* a : {&elastic, &damping, &friction}) a->resize(n);
  }
};
/// What a sphere contact leaves for the owner J of its sphere j, per touching contact: the force
/// on body I [N] (J takes its negative) and the torque on J about its centre [N m], world frame.
/// Its six values side by side: J's gather, which takes its contacts out of contact order, reads
/// one place per contact instead of six arrays.
struct JOutput {
  double fx = 0.0, fy = 0.0, fz = 0.0, tx = 0.0, ty = 0.0, tz = 0.0;
};
/// Entries [p0, p1) of a list through a branch-free touch test: `touches(p)` now; act[p] set to it;
/// every entry written to list (and its old act to was), kept only if it touches, so the touching
/// ones end up listed in order. Returns how many touch. For the sphere pairs and the wall
/// candidates alike.
template <class Touches>
[[gnu::always_inline]] inline std::uint32_t touch_piece(std::size_t p0, std::size_t p1,
                                                        Touches&& touches,
                                                        std::uint8_t* __restrict act,
                                                        std::uint32_t* __restrict list,
                                                        std::uint8_t* __restrict was) {
  std::uint32_t count = 0;
  for (std::size_t p = p0; p < p1; ++p) {
    const bool t = touches(p);
    list[count] = static_cast<std::uint32_t>(p);
    was[count] = act[p];
    act[p] = t;
    count += t;
  }
  return count;
}
/// A piece's `count` touching entries (list, was) moved to touch and prev from k on, and each
/// entry's place noted in slot_of; where prev_slot is not null, each entry's place before (its
/// slot_of until now: meaningful where it was touching) first.
inline void place_touching(const std::uint32_t* __restrict list, const std::uint8_t* __restrict was,
                           std::uint32_t k, std::uint32_t count, std::uint32_t* __restrict touch,
                           std::uint8_t* __restrict prev, std::uint32_t* __restrict slot_of,
                           std::uint32_t* __restrict prev_slot = nullptr) {
  for (std::uint32_t m = 0; m < count; ++m) {
    touch[k + m] = list[m];
    prev[k + m] = was[m];
    if (prev_slot != nullptr) prev_slot[k + m] = slot_of[list[m]];
    slot_of[list[m]] = k + m;
  }
}
/// Counts of pieces at [q + 1] turned into offsets (first[0] = 0); returns the total.
inline std::size_t offsets_from_counts(std::vector<std::uint32_t>& first) {
  if (first.empty()) return 0;
  first[0] = 0;
  for (std::size_t q = 1; q < first.size(); ++q) first[q] += first[q - 1];
  return first.back();
}

/// After the law, for lane k of a block: its history back (into h, where not null: null where the
/// law updated it in place), its force kept for
/// for_each_contact where a pass keeps it apart from the outputs (kept, else null; stored as
/// scalars: an Eigen vector built from two stored lanes is reloaded as one packet, which the store
/// buffer cannot forward: docs/history/performance.md), its force, torques and energy terms in
/// the contact outputs (the energy terms where they are kept), and the impact speed of a contact's
/// first step (checked after the pass, in recheck_new_contacts).
template <class Block, class History>
[[gnu::always_inline]] inline void keep_contact(const Block& blk, std::size_t k, bool was,
                                                History* h, double* kept, ContactOutputs& out,
                                                std::size_t slot, double& fastest_new) {
  if (!was) fastest_new = std::max(fastest_new, blk.approach[k]);
  if (h != nullptr) blk.get_history(k, *h);
  if (kept != nullptr) {
    kept[0] = blk.fx[k];
    kept[1] = blk.fy[k];
    kept[2] = blk.fz[k];
  }
  out.fx[slot] = blk.fx[k];
  out.fy[slot] = blk.fy[k];
  out.fz[slot] = blk.fz[k];
  out.tix[slot] = blk.rix[k];
  out.tiy[slot] = blk.riy[k];
  out.tiz[slot] = blk.riz[k];
  if (out.energies) {
    out.elastic[slot] = blk.elastic[k];
    out.damping[slot] = blk.damping[k];
    out.friction[slot] = blk.friction[k];
  }
}

/// Every lane of a block kept (keep_contact; lane k is entry touch[k] of the list, its history
/// history_at(k) (or null), its kept force kept_at(k) (or null), its output slot slot(k); also(k,
/// entry) for what else a pass keeps of it). Returns the block's fastest first impact [m/s].
template <class Block, class HistoryAt, class KeptAt, class Slot,
          class Also = decltype([](std::size_t, std::uint32_t) {})>
[[gnu::always_inline]] inline double keep_block(const Block& blk, std::size_t size,
                                                const std::uint32_t* __restrict touch,
                                                const std::uint8_t* __restrict was,
                                                HistoryAt&& history_at, KeptAt&& kept_at,
                                                ContactOutputs& out, Slot&& slot,
                                                Also&& also = {}) {
  double fastest_new = 0.0;
  for (std::size_t k = 0; k < size; ++k) {
    const std::uint32_t p = touch[k];
    keep_contact(blk, k, was[k], history_at(k), kept_at(k), out, slot(k), fastest_new);
    also(k, p);
  }
  return fastest_new;
}

/// lane_of[0 .. m): the lanes 0 ... m - 1 (m <= 64) grouped by key(k), the groups in the order of
/// their first lane, ascending within each (a block of several materials' contacts, so that the
/// law runs each pair's contacts in whole SIMD registers; grains::Materials).
template <class Key>
inline void group_lanes(std::size_t m, Key&& key, std::uint32_t* __restrict lane_of) {
  std::uint64_t taken = 0;
  std::size_t placed = 0;
  for (std::size_t k = 0; k < m; ++k) {
    if (taken >> k & 1u) continue;
    const auto g = key(k);
    for (std::size_t q = k; q < m; ++q)
      if (!(taken >> q & 1u) && key(q) == g) {
        lane_of[placed++] = static_cast<std::uint32_t>(q);
        taken |= std::uint64_t{1} << q;
      }
  }
}

/// A block of m contacts of several materials (grains::Materials): its lanes grouped by key
/// (group_lanes), lane k being entry lane_of[k] of the block, and the block's touching entries
/// and previous-touch flags permuted to match into lane_touch, lane_was, which touch and was then
/// point at.
template <class Key, class Touch, class Was>
inline void group_block(std::size_t m, Key&& key, std::uint32_t* __restrict lane_of,
                        std::uint32_t* __restrict lane_touch, std::uint8_t* __restrict lane_was,
                        Touch& touch, Was& was) {
  group_lanes(m, key, lane_of);
  for (std::size_t k = 0; k < m; ++k) {
    lane_touch[k] = touch[lane_of[k]];
    lane_was[k] = was[lane_of[k]];
  }
  touch = lane_touch;
  was = lane_was;
}

/// The fastest of the first `blocks` blocks' first impacts [m/s].
inline double fastest_of(const std::vector<double>& fastest_new, std::size_t blocks) {
  double fastest = 0.0;
  for (std::size_t b = 0; b < blocks; ++b) fastest = std::max(fastest, fastest_new[b]);
  return fastest;
}

}  // namespace grains::detail
