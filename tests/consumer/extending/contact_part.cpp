// docs/extending.md, "A contact part": a damping part of your own, composed with grains' parts.
#include <cmath>
#include <grains/contact/contact_model.hpp>
#include <grains/contact/parts/hooke.hpp>
#include <grains/drivers/collision.hpp>
#include <stdexcept>
#include <string>

#include "check.hpp"

/// A dashpot of constant coefficient c [kg/s]: damping force c v_n, whatever the stiffness.
struct ConstantDashpot {
  double c = 0.0;  ///< [kg/s], >= 0

  void validate() const {
    if (!(c >= 0.0) || !std::isfinite(c))
      throw std::invalid_argument("ConstantDashpot: c must be finite and >= 0 [kg/s], got " +
                                  std::to_string(c));
  }
  template <class Archive>
  void checkpoint(Archive& a) const {
    a.param("c", c);
  }
  std::string detail() const { return ", c = " + std::to_string(c) + " kg/s"; }

  struct Prepared {
    double c = 0.0;
    template <class V, class Mass>
    V coefficient(V, const Mass&) const {
      return V(c);
    }                                                  // c, lane by lane
    double ratio_factor(double) const { return 1.0; }  // the same c at any stiffness
  };
  template <class Normal>
  Prepared prepared(const Normal&) const {
    return {c};
  }
};

int main() {
  const double k = 0.01, zeta = 0.2;  // [N/m], damping ratio
  const grains::contact::CollisionSetup setup{
      .radius1 = 1e-7, .radius2 = 1e-7, .density = 1672.91, .speed = 0.02};
  const double m = setup.density * 4.0 / 3.0 * M_PI * 1e-21, mstar = m / 2;
  grains::ContactModel<grains::contact::Hooke, ConstantDashpot> law{
      {k}, {2.0 * zeta * std::sqrt(mstar * k)}};
  law.steps_per_contact =
      200;  // the linear dashpot's force jumps at first touch: first order in dt
  const auto r = grains::contact::simulate_collision(law, setup);
  // The clamped damped oscillator (grains::contact::hooke_restitution, docs/contacts.md).
  check_close("restitution", r.restitution_normal, grains::contact::hooke_restitution(zeta), 3e-3);
  return failures ? 1 : 0;
}
