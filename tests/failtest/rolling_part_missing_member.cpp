// GRAINS_EXPECT_ERROR: time_step_limit.*invalid
// A rolling part without time_step_limit (which the model's safety check asks of every couple
// part) is refused where ContactModel names it, by the RollingPart concept; the control has it.
#include <grains/contact/contact_model.hpp>
#include <grains/contact/parts/hooke.hpp>
#include <grains/contact/parts/none.hpp>

struct Drag {  // a viscous rolling couple, M = -c w_r, c = 1e-9 N m s/rad
  void validate() const {}
  struct Prepared {
    template <class V>
    grains::contact::Rolling<V> couple(const grains::contact::RollingInput<V>& in) const {
      return {-1e-9 * in.wx, -1e-9 * in.wy, -1e-9 * in.wz, in.sx, in.sy, in.sz, V(0.0)};
    }
  };
  template <class N, class D, class T>
  Prepared prepared(const N&, const D&, const T&) const {
    return {};
  }
#ifdef GRAINS_FAILTEST_CONTROL
  grains::TimeStepLimit time_step_limit(const grains::contact::CoupleScale&) const { return {}; }
#endif
};

int main() {
  grains::ContactModel<grains::contact::Hooke, grains::contact::Undamped,
                       grains::contact::Frictionless, Drag>
      law{{1e3}};
  law.validate();
}
