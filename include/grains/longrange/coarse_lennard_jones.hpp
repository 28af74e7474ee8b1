#pragma once
// grains::CoarseLennardJones: the coarse-grained Lennard-Jones attraction between clump centres of
// mass, exactly as Eq. 9 of C. H. A. Ferraz, "Random packing dynamics of Σ2v(2π/3)-triplets"
// (see docs/scene.md, "The forces"):
//
//   F(r) = m · 24 ε/σ · [2 (σ/r)^13 − (σ/r)^7] r̂      for 2 R_eff < r < 3 R_eff,  0 otherwise,
//   σ = 2^(−5/6) R_eff,
//
// r the distance between the two centres of mass, r̂ pointing from the partner to the body the force
// acts on (F > 0 repels), m the number of primary spheres of a particle (3 for a triplet).
//
// Energy. V is the integral of the force, V(r) = ∫_r^∞ F(r') dr', so F = −dV/dr wherever F is
// defined and the energy balance closes across the window's edges:
//   r ≥ 3 R_eff:          V = 0
//   2 R_eff < r < 3 R_eff: V = m [U(r) − U(3 R_eff)],  U(r) = 4 ε [(σ/r)^12 − (σ/r)^6]
//   r ≤ 2 R_eff:          V = m [U(2 R_eff) − U(3 R_eff)]   (constant: no force inside)
// V is continuous; the FORCE jumps, as the paper defines it: at 3 R_eff from F(3 R_eff)
// (attractive, = 5.85 % of F(2 R_eff)) to 0, and at 2 R_eff from F(2 R_eff) to 0. The whole window
// lies in the attractive tail (the minimum of U is at 2^(1/6) σ = 0.63 R_eff), so F < 0 throughout.
// A step that crosses an edge does work that differs from ΔV by at most |jump| · v_rel · Δt
// (crossing_energy_error_bound); the energy balance must allow for it.
//
// Units: ε in joules. The paper's "µJ" cannot be literal (docs/scene.md, "What cannot be taken
// literally"): 25 µJ would give forces ~1e15 triplet weights. Map the paper's ε through its
// reported ζ_LJ = |Σ F_LJ| / (m g) instead.
//
// Validity: a phenomenological cohesion between bodies of similar size R_eff; it knows nothing of
// their shapes or orientations.
#include <cmath>
#include <grains/concepts/long_range_potential.hpp>
#include <grains/core/time_step_limit.hpp>
#include <grains/passes/long_range_pass.hpp>  // the pass that runs a potential
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace grains {

struct ShiftedForceLennardJones;

struct CoarseLennardJones {
  double epsilon = 0.0;           ///< ε [J], >= 0 (0: no cohesion)
  double effective_radius = 0.0;  ///< R_eff [m], > 0 (3.15e-7 m for the paper's triplets)
  double omega_dt = 0.1;          ///< largest ω Δt the time-step limit allows [1], in (0, 1]

  static constexpr const char* name = "Coarse Lennard-Jones (Eq. 9)";

  double sigma() const noexcept { return 0.56123102415468651 * effective_radius; }  // 2^(-5/6)
  double inner_radius() const noexcept { return 2.0 * effective_radius; }           ///< [m]
  double cutoff() const noexcept { return 3.0 * effective_radius; }                 ///< [m]

  /// Its parameters (compared on load) and state, for checkpoints (grains/io/checkpoint.hpp).
  template <class Archive>
  void checkpoint(Archive& a) const {
    a.param("epsilon", epsilon);
    a.param("effective_radius", effective_radius);
    a.param("omega_dt", omega_dt);
  }

  void validate() const { validate_as("grains::CoarseLennardJones"); }

  /// Radial force F(r) [N] (> 0 repulsive) between two particles of m spheres each.
  double force(double r, double m) const noexcept { return in_window(r) ? raw_force(r, m) : 0.0; }

  /// V(r) [J] as defined in the header comment (continuous, zero beyond the cut-off).
  double energy(double r, double m) const noexcept {
    if (r >= cutoff()) return 0.0;
    const double rr = r > inner_radius() ? r : inner_radius();
    return m * (lj(rr) - lj(cutoff()));
  }

  LongRangePair pair(double r, double m) const noexcept {
    return {in_window(r) ? raw_force(r, m) / r : 0.0, energy(r, m)};
  }

  /// Eq. 9 for the pair loop of a simulation whose particles have m spheres each: the same force
  /// and energy as pair(r, m), from r² and cached constants (no square root, one division).
  struct PairKernel {
    double inner2 = 0.0;        ///< (2 R_eff)² [m²]
    double cutoff2 = 0.0;       ///< (3 R_eff)² [m²]
    double sigma2 = 0.0;        ///< σ² [m²]
    double force_coef = 0.0;    ///< m 24 ε / σ² [N/m]
    double energy_coef = 0.0;   ///< m 4 ε [J]
    double energy_cut = 0.0;    ///< m U(3 R_eff) [J]
    double energy_inner = 0.0;  ///< V for r ≤ 2 R_eff: m [U(2 R_eff) − U(3 R_eff)] [J]
    /// F/r = m 24 ε / σ² · s² (2 s¹² − s⁶) and V = m [U(r) − U(3 R_eff)] with s² = σ² / r², for
    /// any r² ≥ 0 (r² = 0 counts as inside 2 R_eff). Branch-free: in a packed bed a pair is inside
    /// the window, inside 2 R_eff or beyond the cut-off about equally often, and mispredicted
    /// branches would cost more than the arithmetic.
    LongRangePair pair_r2(double r2) const noexcept {
      const double s2 = sigma2 / r2;
      const double s6 = s2 * s2 * s2;
      const bool in = (r2 > inner2) & (r2 < cutoff2);
      const double f = force_coef * s2 * (2.0 * s6 * s6 - s6);
      const double e = energy_coef * (s6 * s6 - s6) - energy_cut;
      return {in ? f : 0.0, in ? e : (r2 < cutoff2 ? energy_inner : 0.0)};
    }
  };
  PairKernel pair_kernel(double m) const noexcept {
    PairKernel k;
    k.inner2 = inner_radius() * inner_radius();
    k.cutoff2 = cutoff() * cutoff();
    k.sigma2 = sigma() * sigma();
    k.force_coef = m * 24.0 * epsilon / k.sigma2;
    k.energy_coef = m * 4.0 * epsilon;
    k.energy_cut = m * lj(cutoff());
    k.energy_inner = energy(inner_radius(), m);
    return k;
  }

  /// The largest force discontinuity |F| at either edge of the window [N].
  double max_force_jump(double m) const noexcept { return std::fabs(raw_force(inner_radius(), m)); }
  /// Bound on the energy error of one step that crosses a window edge [J]: |jump| · v_rel · Δt.
  double crossing_energy_error_bound(double m, double relative_speed, double dt) const noexcept {
    return max_force_jump(m) * std::fabs(relative_speed) * dt;
  }

  /// Largest stiffness |dF/dr| in the window [N/m]; dF/dr = m 24 ε/σ² [7 (σ/r)^8 − 26 (σ/r)^14].
  double max_stiffness(double m) const noexcept {
    return std::fmax(std::fabs(raw_stiffness(inner_radius(), m)),
                     std::fabs(raw_stiffness(cutoff(), m)));
  }

  /// The step the potential tolerates for bodies of at least `min_mass` [kg] with m spheres each:
  /// Δt ≤ omega_dt / ω, ω = √(max|dF/dr| / μ), μ = min_mass / 2 the reduced mass of the lightest
  /// pair. In the window dF/dr > 0 (the attraction weakens outward), so a perturbed pair separates
  /// or closes at rate ω; ω Δt ≤ 0.1 resolves that motion accurately (the explicit step's stability
  /// bound 2/ω for a positive spring is 20 times looser). Returns no limit for ε = 0.
  TimeStepLimit time_step_limit(double min_mass, double m) const {
    return limit_as(min_mass, m, "coarse Lennard-Jones stiffness (Eq. 9)");
  }

 private:
  friend struct ShiftedForceLennardJones;

  bool in_window(double r) const noexcept { return r > inner_radius() && r < cutoff(); }

  double lj(double r) const noexcept {
    const double s2 = sigma() * sigma() / (r * r);
    const double s6 = s2 * s2 * s2;
    return 4.0 * epsilon * (s6 * s6 - s6);
  }
  double raw_force(double r, double m) const noexcept {
    const double s2 = sigma() * sigma() / (r * r);
    const double s6 = s2 * s2 * s2;
    return m * 24.0 * epsilon / r * (2.0 * s6 * s6 - s6);
  }
  double raw_stiffness(double r, double m) const noexcept {
    const double s = sigma() / r;
    const double s2 = s * s, s6 = s2 * s2 * s2, s8 = s6 * s2;
    return m * 24.0 * epsilon / (sigma() * sigma()) * (7.0 * s8 - 26.0 * s8 * s6);
  }

  void validate_as(const char* who) const {
    if (!(epsilon >= 0.0) || !std::isfinite(epsilon))
      throw std::invalid_argument(std::string(who) + ": epsilon must be finite and >= 0 [J], got " +
                                  message_number(epsilon) +
                                  " (it sets the strength of the attraction)");
    if (!(effective_radius > 0.0) || !std::isfinite(effective_radius))
      throw std::invalid_argument(std::string(who) +
                                  ": effective_radius must be finite and > 0 [m], "
                                  "got " +
                                  message_number(effective_radius) +
                                  " (3.15e-7 m for the paper's triplets)");
    if (!(omega_dt > 0.0 && omega_dt <= 1.0))
      throw std::invalid_argument(std::string(who) + ": omega_dt must be in (0, 1], got " +
                                  message_number(omega_dt));
  }

  TimeStepLimit limit_as(double min_mass, double m, const char* term) const {
    if (!(min_mass > 0.0) || !std::isfinite(min_mass))
      throw std::invalid_argument(std::string(term) + ": min_mass must be finite and > 0 [kg]");
    if (!(m > 0.0) || !std::isfinite(m))
      throw std::invalid_argument(std::string(term) + ": spheres per particle must be > 0");
    const double k = max_stiffness(m);
    if (!(k > 0.0)) return {term, std::numeric_limits<double>::infinity(), "epsilon = 0"};
    const double omega = std::sqrt(k / (0.5 * min_mass));
    std::ostringstream os;
    os.precision(4);
    os << "max |dF/dr| = " << k << " N/m at r = 2 R_eff, reduced mass " << 0.5 * min_mass
       << " kg, omega = " << omega << " rad/s, omega dt <= " << omega_dt;
    return {term, omega_dt / omega, os.str()};
  }
};

}  // namespace grains
