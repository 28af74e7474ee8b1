// docs/extending.md, "A whole contact law": the ContactLaw concept written out, without parts.
#include <cmath>
#include <grains/concepts/contact_law.hpp>
#include <grains/drivers/collision.hpp>
#include <grains/passes/contact_passes.hpp>  // the passes that run a contact law
#include <stdexcept>

#include "check.hpp"

/// Elastic soft spheres: F = k d n, stored energy k d^2 / 2, no friction.
struct SoftSpheres {
  double k = 0.0;     ///< stiffness [N/m], > 0
  struct History {};  // nothing remembered between steps

  void validate() const {
    if (!(k > 0.0) || !std::isfinite(k))
      throw std::invalid_argument("SoftSpheres: k must be positive [N/m]");
  }
  grains::ContactForce force(const grains::ContactPoint& p, History&, double) const {
    return {k * p.overlap * p.normal, 0.5 * k * p.overlap * p.overlap, 0.0, 0.0};
  }
  /// A contact lasts pi sqrt(m*/k); 30 steps per contact, for the lightest pair (m* = m / 2).
  grains::TimeStepLimit time_step_limit(const grains::ContactScale& s) const {
    const double t_c = M_PI * std::sqrt(0.5 * s.min_mass / k);
    return {"SoftSpheres contact duration / 30", t_c / 30.0, "t_c = " + std::to_string(t_c) + " s"};
  }
};
static_assert(grains::ContactLaw<SoftSpheres>);

int main() {
  const grains::contact::CollisionSetup setup{
      .radius1 = 1e-7, .radius2 = 1e-7, .density = 1672.91, .speed = 0.02};
  const double m = setup.density * 4.0 / 3.0 * M_PI * 1e-21;
  const auto r = grains::contact::simulate_collision(SoftSpheres{0.01}, setup);
  check_close("contact duration [s]", r.contact_duration, M_PI * std::sqrt(0.5 * m / 0.01), 0.01);
  check_close("restitution", r.restitution_normal, 1.0, 2e-3);
  return failures ? 1 : 0;
}
