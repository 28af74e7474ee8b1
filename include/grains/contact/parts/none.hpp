#pragma once
// grains::contact::Undamped: no normal damping (elastic contacts; energy is conserved to the
// integrator's accuracy). grains::contact::Frictionless (no tangential force) is in
// contact_model.hpp. Parts of grains::ContactModel.
#include <string>

namespace grains::contact {

struct Undamped {
  void validate() const {}
  template <class A>
  void checkpoint(A&) const {}
  std::string detail() const { return ""; }
  static Undamped mix(const Undamped&, const Undamped&) { return {}; }
  struct Prepared {
    template <class V, class Mass>
    [[gnu::always_inline]] V coefficient(V, const Mass&) const {
      return V(0.0);
    }
    double ratio_factor(double) const { return 0.0; }
  };
  template <class Normal>
  Prepared prepared(const Normal&) const {
    return {};
  }
};

}  // namespace grains::contact
