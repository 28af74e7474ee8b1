#pragma once
// grains::contact::Undamped: no normal damping (elastic contacts; energy is conserved to the
// integrator's accuracy), and grains::contact::Frictionless: no tangential force (also what an
// inactive tangential part runs as). Parts of grains::ContactModel.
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

struct Frictionless {
  static Frictionless mix(const Frictionless&, const Frictionless&) { return {}; }
  void validate() const {}
  template <class A>
  void checkpoint(A&) const {}
  struct Prepared {
    bool active() const { return false; }
  };
  template <class N, class D>
  Prepared prepared(const N&, const D&) const {
    return {};
  }
};

}  // namespace grains::contact
