#pragma once
// Structure-of-arrays state of the rigid bodies: one contiguous array per component, so that the
// per-body loops (translation, rotation, sphere placement) run over unit-stride memory and
// vectorise.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <grains/core/aligned_vector.hpp>

namespace grains {

/// Per-body state. Time levels (velocity-Verlet / kick-drift-kick): after Simulation::step() every
/// array is synchronous at the current time; during the force evaluation v and omega are the
/// half-step (kicked) values.
struct BodyArrays {
  AlignedVector<double> x, y, z;         ///< centre of mass [m], world frame
  AlignedVector<double> vx, vy, vz;      ///< centre-of-mass velocity [m/s], world frame
  AlignedVector<double> q0, q1, q2, q3;  ///< orientation body -> world, unit quaternion, scalar q0
  AlignedVector<double> wx, wy, wz;      ///< angular velocity [rad/s], body frame (principal axes)
  AlignedVector<double> owx, owy, owz;   ///< angular velocity [rad/s], world frame (for contacts)
  AlignedVector<double> fx, fy, fz;      ///< total force [N], world frame
  AlignedVector<double> tx, ty, tz;  ///< total torque about the centre of mass [N m], world frame
  AlignedVector<double> mass;        ///< [kg]
  AlignedVector<double> inv_mass;    ///< [1/kg]
  AlignedVector<double> ix, iy, iz;  ///< principal moments of inertia [kg m^2]
  // The energy ledger of the body's contacts (the sphere contacts of which it owns sphere i, and
  // its wall contacts), each summed in contact-list order: the elastic energy stored in them at
  // the last force evaluation, and the work their normal damping and their friction dissipated
  // since t0 (each step's sum added, step by step). The scene's energies are the exact sums of
  // these over the bodies (Simulation::energy), so that they do not depend on the thread or rank
  // count: each body's entries are formed by the thread or rank that owns it, in the same order.
  AlignedVector<double> contact_elastic;   ///< [J]
  AlignedVector<double> contact_damping;   ///< [J]
  AlignedVector<double> contact_friction;  ///< [J]

  std::size_t size() const noexcept { return x.size(); }

  // The two lists as tables, one row per kind of array (clang-format would put each entry on a
  // line of its own).
  // clang-format off
  /// Every per-body array (for passes that treat them alike: resize, reorder, save).
  std::array<AlignedVector<double>*, 30> arrays() {
    return {&x,   &y,   &z,  &vx, &vy, &vz, &q0, &q1, &q2,   &q3,       &wx, &wy, &wz, &owx,
            &owy, &owz, &fx, &fy, &fz, &tx, &ty, &tz, &mass, &inv_mass, &ix, &iy, &iz,
            &contact_elastic, &contact_damping, &contact_friction};
  }
  /// Their names, in the order of arrays().
  static constexpr std::array<const char*, 30> array_names = {
      "x",   "y",   "z",  "vx", "vy", "vz", "q0", "q1", "q2",   "q3",       "wx", "wy", "wz", "owx",
      "owy", "owz", "fx", "fy", "fz", "tx", "ty", "tz", "mass", "inv_mass", "ix", "iy", "iz",
      "contact_elastic", "contact_damping", "contact_friction"};
  // clang-format on
  std::array<const AlignedVector<double>*, 30> arrays() const {
    auto a = const_cast<BodyArrays*>(this)->arrays();
    std::array<const AlignedVector<double>*, 30> c;
    for (std::size_t k = 0; k < a.size(); ++k) c[k] = a[k];
    return c;
  }
  template <class F>
  void for_each_array(F&& f) {
    for (auto* a : arrays()) f(*a);
  }

  void resize(std::size_t n) {
    for (auto* a : arrays()) a->resize(n, a == &q0 ? 1.0 : 0.0);
  }

  Eigen::Vector3d position(std::size_t i) const { return {x[i], y[i], z[i]}; }
  Eigen::Vector3d velocity(std::size_t i) const { return {vx[i], vy[i], vz[i]}; }
  Eigen::Quaterniond orientation(std::size_t i) const { return {q0[i], q1[i], q2[i], q3[i]}; }
  Eigen::Vector3d omega_body(std::size_t i) const { return {wx[i], wy[i], wz[i]}; }
  Eigen::Vector3d omega_world(std::size_t i) const { return {owx[i], owy[i], owz[i]}; }
  Eigen::Vector3d force(std::size_t i) const { return {fx[i], fy[i], fz[i]}; }
  Eigen::Vector3d torque(std::size_t i) const { return {tx[i], ty[i], tz[i]}; }
  Eigen::Vector3d principal_moments(std::size_t i) const { return {ix[i], iy[i], iz[i]}; }

  void set_position(std::size_t i, const Eigen::Vector3d& p) {
    x[i] = p.x();
    y[i] = p.y();
    z[i] = p.z();
  }
  void set_velocity(std::size_t i, const Eigen::Vector3d& v) {
    vx[i] = v.x();
    vy[i] = v.y();
    vz[i] = v.z();
  }
  void set_orientation(std::size_t i, const Eigen::Quaterniond& q) {
    q0[i] = q.w();
    q1[i] = q.x();
    q2[i] = q.y();
    q3[i] = q.z();
  }
  void set_omega_body(std::size_t i, const Eigen::Vector3d& w) {
    wx[i] = w.x();
    wy[i] = w.y();
    wz[i] = w.z();
  }
  void set_omega_world(std::size_t i, const Eigen::Vector3d& w) {
    owx[i] = w.x();
    owy[i] = w.y();
    owz[i] = w.z();
  }

  void add_force(std::size_t i, const Eigen::Vector3d& f) {
    fx[i] += f.x();
    fy[i] += f.y();
    fz[i] += f.z();
  }
  void add_torque(std::size_t i, const Eigen::Vector3d& t) {
    tx[i] += t.x();
    ty[i] += t.y();
    tz[i] += t.z();
  }

  void clear_forces() noexcept { clear_forces(0, size()); }
  /// The forces and torques of bodies [first, last) to zero.
  void clear_forces(std::size_t first, std::size_t last) noexcept {
    for (auto* a : {&fx, &fy, &fz, &tx, &ty, &tz})
      std::fill(a->begin() + first, a->begin() + last, 0.0);
  }
};

/// Per-primary-sphere state. The spheres of body b are contiguous: first_sphere(b) ... + count.
struct SphereArrays {
  AlignedVector<double> x, y, z;       ///< world position of the sphere centre [m]
  AlignedVector<double> bx, by, bz;    ///< centre in the owner's body frame [m]
  AlignedVector<double> radius;        ///< [m]
  AlignedVector<std::uint32_t> owner;  ///< index of the owning body

  std::size_t size() const noexcept { return x.size(); }
  /// Every per-sphere array of doubles (all but owner).
  std::array<AlignedVector<double>*, 7> double_arrays() {
    return {&x, &y, &z, &bx, &by, &bz, &radius};
  }
  static constexpr std::array<const char*, 7> double_array_names = {"x",  "y",  "z",     "bx",
                                                                    "by", "bz", "radius"};
  std::array<const AlignedVector<double>*, 7> double_arrays() const {
    return {&x, &y, &z, &bx, &by, &bz, &radius};
  }
  template <class F>
  void for_each_double_array(F&& f) {
    for (auto* a : double_arrays()) f(*a);
  }
  void resize(std::size_t n) {
    for (auto* a : double_arrays()) a->resize(n, 0.0);
    owner.resize(n, 0);
  }
  Eigen::Vector3d position(std::size_t s) const { return {x[s], y[s], z[s]}; }
  Eigen::Vector3d body_offset(std::size_t s) const { return {bx[s], by[s], bz[s]}; }
};

}  // namespace grains
