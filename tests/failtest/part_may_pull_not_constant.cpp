// GRAINS_EXPECT_ERROR: may_pull_is_a_static_constexpr_bool
// A normal part whose may_pull (its elastic force may be tensile: the clamp keeps its pull) is
// not a static constexpr bool is refused where ContactModel names it, by the NormalPart concept,
// naming the requirement; the control declares it constexpr.
#include <grains/contact/contact_model.hpp>
#include <grains/contact/parts/none.hpp>

struct Sticky {  // a linear spring, k = 1e3 N/m, with a constant pull of 1e-9 N
  static constexpr const char* name = "Sticky";
#ifdef GRAINS_FAILTEST_CONTROL
  static constexpr bool may_pull = true;
#else
  static inline bool may_pull = true;  // a run-time flag: the clamp is chosen at compile time
#endif
  void validate() const {}
  struct Prepared {
    template <class V>
    grains::contact::Elastic<V> elastic(V d, V) const {
      return {1e3 * d - 1e-9, V(1e3), 500.0 * d * d - 1e-9 * d};
    }
  };
  Prepared prepared() const { return {}; }
  double contact_duration(double m, double, double) const { return 3.14159 * std::sqrt(m / 1e3); }
  double max_overlap(double m, double, double v) const { return v * std::sqrt(m / 1e3); }
  double stiffness_at(double, double) const { return 1e3; }
};

int main() {
  grains::ContactModel<Sticky, grains::contact::Undamped> law;
  law.validate();
}
