#pragma once
// grains::contact::Undamped: no normal damping (elastic contacts; energy is conserved to the
// integrator's accuracy), grains::contact::Frictionless: no tangential force (also what an
// inactive tangential part runs as), and grains::contact::NoRolling, NoTwisting: no couple (the
// model's default slots; their code is not compiled at all). Parts of grains::ContactModel.
#include <grains/contact/part_types.hpp>
#include <grains/core/time_step_limit.hpp>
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

/// The empty couple slot (rolling or twisting): ContactModel compiles no couple code for it.
template <int Tag>
struct NoCouple {
  static NoCouple mix(const NoCouple&, const NoCouple&) { return {}; }
  void validate() const {}
  template <class A>
  void checkpoint(A&) const {}
  /// No couple (never called: the model compiles no couple code for this slot; present so
  /// that the concepts RollingPart and TwistingPart hold without exceptions).
  struct Prepared {
    template <class V>
    Rolling<V> couple(const RollingInput<V>&) const {
      return {V(0.0), V(0.0), V(0.0), V(0.0), V(0.0), V(0.0), V(0.0)};
    }
    template <class V>
    Twisting<V> couple(const TwistingInput<V>&) const {
      return {V(0.0), V(0.0), V(0.0)};
    }
  };
  template <class N, class D, class T>
  Prepared prepared(const N&, const D&, const T&) const {
    return {};
  }
  template <class S>
  TimeStepLimit time_step_limit(const S&) const {
    return {};
  }
};
using NoRolling = NoCouple<0>;
using NoTwisting = NoCouple<1>;

}  // namespace grains::contact
