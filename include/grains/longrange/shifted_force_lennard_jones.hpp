#pragma once
// grains::ShiftedForceLennardJones: Eq. 9 of Ferraz (docs/scene.md, "The forces")
// with the force shifted by its cut-off value, so that force and energy are continuous at
// r_c = 3 R_eff:
//
//   F_sf(r) = F(r) − F(r_c)                              for 2 R_eff < r < r_c,  0 otherwise,
//   V_sf(r) = ∫_r^∞ F_sf = m [U(r) − U(r_c)] + (r − r_c) F(r_c)   in the window,
//   V_sf(r ≤ 2 R_eff) = V_sf(2 R_eff),  V_sf(r ≥ r_c) = 0,
//
// with F, U, σ, m as in grains::CoarseLennardJones. This is the shifted-force potential
// (Allen & Tildesley, Computer Simulation of Liquids, Oxford, "shifted-force potential"): of the
// two usual cut-off treatments it is the one that also removes the force jump; shifting only the
// energy would add nothing here, because the integral-defined energy of CoarseLennardJones is
// already continuous. Why shift at all: a pair that leaves the window at r_c then gets no
// step-size-dependent kick, so the energy balance closes without the |jump| v Δt error. Cost: the
// force differs from Eq. 9 by the constant F(r_c) = 5.85 % of F(2 R_eff) (F ∝ r^-7 to 1e-3, and
// (2/3)^7 = 0.0585), and the attraction vanishes smoothly at r_c.
//
// The inner edge 2 R_eff keeps the paper's definition: the force still jumps there, from
// F(2 R_eff) − F(r_c) to 0 (max_force_jump).
#include <cmath>
#include <grains/concepts/long_range_potential.hpp>
#include <grains/core/time_step_limit.hpp>
#include <grains/longrange/coarse_lennard_jones.hpp>

namespace grains {

struct ShiftedForceLennardJones {
  double epsilon = 0.0;           ///< ε [J], >= 0
  double effective_radius = 0.0;  ///< R_eff [m], > 0
  double omega_dt = 0.1;          ///< largest ω Δt the time-step limit allows [1], in (0, 1]

  static constexpr const char* name = "shifted-force coarse Lennard-Jones (Eq. 9)";

  CoarseLennardJones unshifted() const noexcept { return {epsilon, effective_radius, omega_dt}; }
  double sigma() const noexcept { return unshifted().sigma(); }
  double inner_radius() const noexcept { return 2.0 * effective_radius; }  ///< [m]
  double cutoff() const noexcept { return 3.0 * effective_radius; }        ///< [m]

  /// Its parameters (compared on load) and state, for checkpoints (grains/io/checkpoint.hpp).
  template <class Archive>
  void checkpoint(Archive& a) const {
    a.param("epsilon", epsilon);
    a.param("effective_radius", effective_radius);
    a.param("omega_dt", omega_dt);
  }

  void validate() const { unshifted().validate_as("grains::ShiftedForceLennardJones"); }

  /// Radial force F_sf(r) [N] (> 0 repulsive).
  double force(double r, double m) const noexcept {
    const CoarseLennardJones u = unshifted();
    return u.in_window(r) ? u.raw_force(r, m) - u.raw_force(cutoff(), m) : 0.0;
  }

  /// V_sf(r) [J], continuous, zero from the cut-off on.
  double energy(double r, double m) const noexcept {
    const double rc = cutoff();
    if (r >= rc) return 0.0;
    const CoarseLennardJones u = unshifted();
    const double rr = r > inner_radius() ? r : inner_radius();
    return m * (u.lj(rr) - u.lj(rc)) + (rr - rc) * u.raw_force(rc, m);
  }

  LongRangePair pair(double r, double m) const noexcept { return {force(r, m) / r, energy(r, m)}; }

  /// |F_sf| just inside 2 R_eff, the only jump left [N].
  double max_force_jump(double m) const noexcept {
    const CoarseLennardJones u = unshifted();
    return std::fabs(u.raw_force(inner_radius(), m) - u.raw_force(cutoff(), m));
  }
  double crossing_energy_error_bound(double m, double relative_speed, double dt) const noexcept {
    return max_force_jump(m) * std::fabs(relative_speed) * dt;
  }

  /// Same stiffness as Eq. 9 (the shift is a constant force).
  double max_stiffness(double m) const noexcept { return unshifted().max_stiffness(m); }

  /// As CoarseLennardJones::time_step_limit.
  TimeStepLimit time_step_limit(double min_mass, double m) const {
    return unshifted().limit_as(min_mass, m, "shifted-force Lennard-Jones stiffness (Eq. 9)");
  }
};

}  // namespace grains
