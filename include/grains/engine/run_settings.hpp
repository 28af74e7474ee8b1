#pragma once
// grains::RunSettings: what a run is set to before initialize() (Simulation's setters): the time
// step, the impact speed it is checked for, the order bodies are stored in, whether particles
// may overlap at the start, and whether the contacts' energies are tracked. Each setter checks
// its value; initialize() checks the step.
#include <grains/state/body_order.hpp>
#include <optional>

namespace grains {

struct RunSettings {
  double time_step = 0.0;  ///< [s] (0: not set)
  /// The largest relative impact speed the scene expects [m/s]; unset: estimated at initialize().
  std::optional<double> expected_impact_speed;
  BodyOrder body_order = BodyOrder::space_filling;
  /// A restart from a saved state: particles may overlap each other or a wall at initialize().
  bool accept_initial_overlaps = false;
  /// The contacts' energy terms and each body's ledger of them (Simulation::energy); without,
  /// the step skips them, energy() is refused, and the trajectory is the same to the bit.
  bool energy_tracking = true;
};

}  // namespace grains
