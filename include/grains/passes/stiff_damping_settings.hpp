#pragma once
// grains::StiffDampingSolver and grains::StiffDampingReport: how the stiff damping's implicit
// impulses are solved and what the solves took (passes/stiff_damping.hpp; docs/contacts.md,
// "Stiff damping"), apart from the solve so that the engine's API names them without parsing it.
#include <cstddef>
#include <cstdint>

namespace grains {

/// How the stiff normal damping's implicit impulses are solved (Simulation::stiff_damping_solver).
struct StiffDampingSolver {
  enum class Method : std::uint8_t {
    accelerated_gradient,
    gauss_seidel,
    conjugate_gradient,
    /// Conjugate gradients preconditioned by a smoothed-aggregation V-cycle (Eq. 5 as printed
    /// only; docs/contacts.md, "Stiff damping").
    multilevel_conjugate_gradient,
    /// Conjugate gradients preconditioned by symmetric Gauss-Seidel in Gauss-Seidel's colour
    /// order, through Eisenstat's trick (Eq. 5 as printed only; docs/contacts.md, "Stiff
    /// damping").
    gauss_seidel_conjugate_gradient,
    /// gauss_seidel where Eq. 5 is clamped, gauss_seidel_conjugate_gradient as printed.
    automatic
  };
  /// automatic by default: where the impulses have bounds (Eq. 5 clamped) over-relaxed
  /// Gauss-Seidel, which took less time than the accelerated gradient in every scene measured;
  /// as printed conjugate gradients preconditioned by symmetric Gauss-Seidel, which took less
  /// time than Gauss-Seidel in the settled bed and the deep columns, and whose iterations grow
  /// less with depth (docs/contacts.md, "Stiff damping", Cost).
  Method method = Method::automatic;
  /// Stop when no contact's impulse would change by more than this fraction of the largest
  /// impulse (damping or elastic, F_el dt) in the network [1].
  double tolerance = 1e-8;
  /// Gauss-Seidel's over-relaxation factor omega in (0, 2) [1]: each sweep after the first
  /// `relaxation_from` moves a contact's impulse omega times its Gauss-Seidel change (projected
  /// successive over-relaxation); 1 is plain Gauss-Seidel. Unused by the other methods.
  /// 1.7 took 3.4x fewer sweeps than 1 in a settled bed at tolerance 1e-8 (1.3, 1.5 and 1.8 took
  /// more than 1.7 there, 1.9 more at 1e-6; docs/contacts.md, "Stiff damping", Cost).
  double relaxation = 1.7;
  /// The plain Gauss-Seidel sweeps each solve makes before over-relaxing [1]: a settling scene's
  /// short solves (~10 sweeps) took 2.4x more sweeps over-relaxed from the first.
  std::size_t relaxation_from = 8;
  /// A solve that has not converged after this many iterations (gradient steps or sweeps) stops
  /// the run with an error naming its residual.
  std::size_t max_iterations = 100000;
  /// multilevel_conjugate_gradient only: keep the coarse operators of the step the hierarchy was
  /// built, also across small changes of the contact graph (multilevel_rebuild_fraction), instead
  /// of recomputing them from each step's H through the kept prolongators and rebuilding at every
  /// change of the graph (a stale but still SPD preconditioner, and fewer builds: measured in
  /// docs/contacts.md, "Stiff damping", Cost).
  bool multilevel_keep_coarse = true;
  /// multilevel_conjugate_gradient with multilevel_keep_coarse: the hierarchy is kept across
  /// changes of the contact graph until this fraction of the contacts it was built on differ (new
  /// plus ended, over those it was built on) [1]; 0 rebuilds it at every change.
  double multilevel_rebuild_fraction = 0.05;
};

/// What the stiff damping's solves took, counted since initialize()
/// (Simulation::stiff_damping_report).
struct StiffDampingReport {
  std::size_t solves = 0;          ///< one per step, and one at initialize()
  std::size_t iterations = 0;      ///< gradient steps or sweeps, all solves together
  std::size_t max_iterations = 0;  ///< the most one solve took
  std::size_t last_iterations = 0;
  std::size_t last_contacts = 0;  ///< contacts in the last solve (sphere pairs and walls)
  double last_residual = 0.0;     ///< the last solve's residual over its scale [1]
  /// multilevel_conjugate_gradient: hierarchies built (the contact graph changed), and the last
  /// one's levels.
  std::size_t multilevel_builds = 0;
  std::size_t multilevel_levels = 0;
  double mean_iterations() const {
    return solves ? static_cast<double>(iterations) / static_cast<double>(solves) : 0.0;
  }
};

}  // namespace grains
