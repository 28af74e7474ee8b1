// docs/extending.md, "A long-range potential": a pair force of your own between body centres.
#include <cmath>
#include <grains/grains.hpp>
#include <stdexcept>
#include <string>

#include "check.hpp"

/// A harmonic bond V = k (r - r0)^2 / 2 between every two bodies closer than the cut-off (shifted
/// to 0 there, so that a pair entering or leaving the range makes no energy jump).
struct HarmonicPairs {
  double k = 0.0;      ///< stiffness [N/m], > 0
  double r0 = 0.0;     ///< rest length [m], > 0
  double r_cut = 0.0;  ///< cut-off [m], > r0

  void validate() const {
    if (!(k > 0.0 && r0 > 0.0 && r_cut > r0))
      throw std::invalid_argument("HarmonicPairs: need k > 0, 0 < r0 < r_cut");
  }
  double cutoff() const { return r_cut; }
  /// Force over r and energy of one pair at distance r (m: spheres per body, unused here).
  grains::LongRangePair pair(double r, double) const {
    if (r >= r_cut) return {};
    const double shift = 0.5 * k * (r_cut - r0) * (r_cut - r0);
    return {-k * (r - r0) / r, 0.5 * k * (r - r0) * (r - r0) - shift};
  }
  /// Bodies of mass m oscillate at w = sqrt(2 k / m) (reduced mass m / 2): 30 steps per period.
  grains::TimeStepLimit time_step_limit(double min_mass, double) const {
    const double period = 2.0 * M_PI / std::sqrt(2.0 * k / min_mass);
    return {"HarmonicPairs period / 30", period / 30.0, "period " + std::to_string(period) + " s"};
  }
};
static_assert(grains::LongRangePotential<HarmonicPairs>);

int main() {
  const grains::Sphere ball(1e-7, 2500.0);
  const double k = 1e-3, r0 = 1e-6, stretch = 1e-8;  // [N/m], [m], [m]
  grains::Simulation<grains::Sphere, HarmonicPairs> sim{HarmonicPairs{k, r0, 2.0 * r0}};
  sim.add_particle(ball, {0, 0, 0});
  sim.add_particle(ball, {r0 + stretch, 0, 0});
  const double period = 2.0 * M_PI / std::sqrt(2.0 * k / ball.mass());
  sim.set_time_step(period / 1000.0);
  // The separation follows r0 + stretch cos(w t): after half a period it is r0 - stretch.
  sim.run(500);
  check_close("separation after half a period [m]", sim.bodies().x[1] - sim.bodies().x[0],
              r0 - stretch, 1e-5);
  sim.run(500);
  check_close("separation after a period [m]", sim.bodies().x[1] - sim.bodies().x[0], r0 + stretch,
              1e-5);
  return failures ? 1 : 0;
}
