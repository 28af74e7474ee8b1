// GRAINS_EXPECT_ERROR: couple.*invalid
// A twisting part whose couple() is written for double lanes only is refused where ContactModel
// names it, by the TwistingPart concept (the lane kernel also runs it on SIMD registers); the
// control is a template on V.
#include <grains/contact/contact_model.hpp>
#include <grains/contact/parts/hooke.hpp>
#include <grains/contact/parts/none.hpp>

struct TwistDrag {  // a viscous twisting couple, M = -c w_n, c = 1e-9 N m s/rad
  void validate() const {}
  struct Prepared {
#ifdef GRAINS_FAILTEST_CONTROL
    template <class V>
    grains::contact::Twisting<V> couple(const grains::contact::TwistingInput<V>& in) const {
      return {-1e-9 * in.rate, in.angle, V(0.0)};
    }
#else
    template <class V>
    grains::contact::Twisting<double> couple(
        const grains::contact::TwistingInput<double>& in) const {
      return {-1e-9 * in.rate, in.angle, 0.0};
    }
#endif
  };
  template <class N, class D, class T>
  Prepared prepared(const N&, const D&, const T&) const {
    return {};
  }
  grains::TimeStepLimit time_step_limit(const grains::contact::CoupleScale&) const { return {}; }
};

int main() {
  grains::ContactModel<grains::contact::Hooke, grains::contact::Undamped,
                       grains::contact::Frictionless, grains::contact::NoRolling, TwistDrag>
      law{{1e3}};
  law.validate();
}
