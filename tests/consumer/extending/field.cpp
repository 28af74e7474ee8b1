// docs/extending.md, "A field": a body force of your own, beside grains' Gravity.
#include <cmath>
#include <cstddef>
#include <grains/grains.hpp>
#include <stdexcept>

#include "check.hpp"

/// Linear drag towards rest, F = -m v / tau (a Stokes-like damping of each body).
struct LinearDrag {
  double tau = 0.0;  ///< relaxation time [s], > 0

  void validate() const {
    if (!(tau > 0.0) || !std::isfinite(tau))
      throw std::invalid_argument("LinearDrag: tau must be positive [s]");
  }
  void add_forces(grains::BodyArrays& b) const { add_forces(b, 0, b.size()); }
  /// Bodies [first, last) alone: each thread of a step adds the force to its own share.
  void add_forces(grains::BodyArrays& b, std::size_t first, std::size_t last) const {
    for (std::size_t i = first; i < last; ++i) {
      b.fx[i] -= b.mass[i] * b.vx[i] / tau;
      b.fy[i] -= b.mass[i] * b.vy[i] / tau;
      b.fz[i] -= b.mass[i] * b.vz[i] / tau;
    }
  }
  /// Drag is not conservative: no potential (its work is missing from the energy report).
  double potential_energy(const grains::BodyArrays&) const { return 0.0; }
};
static_assert(grains::Field<LinearDrag>);

int main() {
  const double g = 9.81, tau = 1e-3, dt = 1e-6;  // [m/s^2], [s], [s]
  grains::Simulation<grains::Sphere, grains::Gravity, LinearDrag> sim{grains::Gravity{{0, 0, -g}},
                                                                      LinearDrag{tau}};
  sim.add_particle(grains::Sphere(1e-6, 2500.0), {0, 0, 0});
  sim.set_time_step(dt);
  sim.run(3000);
  // From rest: v(t) = -g tau (1 - exp(-t / tau)).
  check_close("v_z(3 ms) [m/s]", sim.bodies().vz[0], -g * tau * (1.0 - std::exp(-sim.time() / tau)),
              1e-4);
  return failures ? 1 : 0;
}
