#pragma once
// The contact pass's working set: one block of touching contacts as lanes (structure of arrays),
// small enough to stay in the L1 cache, reused every step (no allocation per contact or step).
//
// A pass over contacts runs, per block: gather (body and sphere state by index, the history of
// each contact into columns), geometry in SIMD lanes, the law in SIMD lanes
// (ContactLaw's lane-wise kernel, or its force() contact by contact when it offers none), then a
// scatter in the contacts' list order (history back, forces and torques onto the bodies, energy
// sums), so the result does not depend on the block or lane width.
#include <Eigen/Core>
#include <cstring>
#include <cstddef>
#include <cstdint>

#include <grains/concepts/contact_law.hpp>
#include <grains/core/simd.hpp>
#include <grains/core/vectorize.hpp>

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

template <class Kernel, class History>
struct ContactBlock {
  static constexpr std::size_t capacity = 64;  ///< contacts per block (a multiple of any lane width)
  /// The law evaluates lanes (and the history is kept as columns) or one contact at a time.
  static constexpr bool lane_kernel = LaneContactKernel<Kernel, History>;
  static constexpr std::size_t fields = lane_kernel ? sizeof(History) / sizeof(double) : 0;
  /// The law has several materials (grains::Materials): each contact carries its pair's index.
  static constexpr bool material_pairs = MaterialPairKernel<Kernel>;

  // Gathered state [m]. Sphere pairs: d = x_a - x_b, arms start as x_b - X_I and x_b - X_J and
  // become the contact point's arms (then the torques [N m]); `reach` is r_a + r_b, `radius_b` r_b.
  alignas(64) double dx[capacity], dy[capacity], dz[capacity];
  alignas(64) double reach[capacity], radius_b[capacity];
  alignas(64) double wix[capacity], wiy[capacity], wiz[capacity];  ///< world omega of body I [rad/s]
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
  // the loads around them (measured: the transposition cost more than the law).
  static constexpr std::size_t stride = capacity + 8;
  alignas(64) double columns[lane_kernel ? fields * stride : 1];
  History history[lane_kernel ? 1 : capacity];
  // Last, so that a law of one material keeps the layout above (the stride's reason) unchanged.
  std::uint32_t pair[material_pairs ? capacity : 1];  ///< ContactPoint::pair, where material_pairs

  void set_history(std::size_t k, const History& h) {
    if constexpr (lane_kernel) {
      const auto* bytes = reinterpret_cast<const unsigned char*>(&h);
      for (std::size_t f = 0; f < fields; ++f) std::memcpy(&columns[f * stride + k], bytes + f * sizeof(double), sizeof(double));
    } else {
      history[k] = h;
    }
  }
  void get_history(std::size_t k, History& h) const {
    if constexpr (lane_kernel) {
      auto* bytes = reinterpret_cast<unsigned char*>(&h);
      for (std::size_t f = 0; f < fields; ++f) std::memcpy(bytes + f * sizeof(double), &columns[f * stride + k], sizeof(double));
    } else {
      h = history[k];
    }
  }

  ContactLanes lanes(std::size_t n) {
    return ContactLanes{n, nx, ny, nz, overlap, reff, meff, vx, vy, vz, fx, fy, fz, elastic, damping,
                        friction, columns, stride, material_pairs ? pair : nullptr};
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
    const V ax = load<V>(rix + k) + n_x * t, ay = load<V>(riy + k) + n_y * t, az = load<V>(riz + k) + n_z * t;
    const V bx = load<V>(rjx + k) + n_x * t, by = load<V>(rjy + k) + n_y * t, bz = load<V>(rjz + k) + n_z * t;
    const V ix = load<V>(wix + k), iy = load<V>(wiy + k), iz = load<V>(wiz + k);
    const V jx = load<V>(wjx + k), jy = load<V>(wjy + k), jz = load<V>(wjz + k);
    const V ux = load<V>(vx + k) + (iy * az - iz * ay) - (jy * bz - jz * by);
    const V uy = load<V>(vy + k) + (iz * ax - ix * az) - (jz * bx - jx * bz);
    const V uz = load<V>(vz + k) + (ix * ay - iy * ax) - (jx * by - jy * bx);
    store(nx + k, n_x); store(ny + k, n_y); store(nz + k, n_z);
    store(overlap + k, ov);
    store(rix + k, ax); store(riy + k, ay); store(riz + k, az);
    store(rjx + k, bx); store(rjy + k, by); store(rjz + k, bz);
    store(vx + k, ux); store(vy + k, uy); store(vz + k, uz);
    store(approach + k, V(-(ux * n_x + uy * n_y + uz * n_z)));
  }

  GRAINS_NOINLINE void sphere_geometry(std::size_t n) { simd::lanewise(n, [this]<class V>(std::size_t k) { sphere_geometry<V>(k); }); }

  /// Torques of lanes k ...: the arms become r_i x f and -(r_j x f) [N m] (for a wall contact the
  /// second pair of arms is unused).
  template <class V>
  [[gnu::always_inline]] inline void torques(std::size_t k) {
    using simd::load, simd::store;
    const V f_x = load<V>(fx + k), f_y = load<V>(fy + k), f_z = load<V>(fz + k);
    const V ax = load<V>(rix + k), ay = load<V>(riy + k), az = load<V>(riz + k);
    const V bx = load<V>(rjx + k), by = load<V>(rjy + k), bz = load<V>(rjz + k);
    store(rix + k, V(ay * f_z - az * f_y));
    store(riy + k, V(az * f_x - ax * f_z));
    store(riz + k, V(ax * f_y - ay * f_x));
    store(rjx + k, V(bz * f_y - by * f_z));
    store(rjy + k, V(bx * f_z - bz * f_x));
    store(rjz + k, V(by * f_x - bx * f_y));
  }

  GRAINS_NOINLINE void torques(std::size_t n) { simd::lanewise(n, [this]<class V>(std::size_t k) { torques<V>(k); }); }

  /// The law over lanes 0 ... n-1: its lane-wise kernel, else force() contact by contact.
  GRAINS_NOINLINE void evaluate(const Kernel& kernel, std::size_t n, double dt) {
    if constexpr (lane_kernel) {
      kernel.force_lanes(lanes(n), dt);
    } else {
      for (std::size_t k = 0; k < n; ++k) {
        const ContactPoint p{Eigen::Vector3d(nx[k], ny[k], nz[k]), overlap[k], reff[k], meff[k],
                             Eigen::Vector3d(vx[k], vy[k], vz[k]), material_pairs ? pair[k] : 0u};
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

}  // namespace grains::detail
