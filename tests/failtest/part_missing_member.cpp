// GRAINS_EXPECT_ERROR: max_overlap.*invalid
// A normal part without max_overlap (which the impact check and the time-step limit need) is
// refused where ContactModel names it, by the NormalPart concept; the control has the member.
#include <grains/contact/contact_model.hpp>
#include <grains/contact/parts/none.hpp>

struct Spring {  // a linear spring, k = 1e3 N/m
  static constexpr const char* name = "Spring";
  void validate() const {}
  struct Prepared {
    template <class V>
    grains::contact::Elastic<V> elastic(V d, V) const {
      return {1e3 * d, V(1e3), 500.0 * d * d};
    }
  };
  Prepared prepared() const { return {}; }
  double contact_duration(double m, double, double) const { return 3.14159 * std::sqrt(m / 1e3); }
#ifdef GRAINS_FAILTEST_CONTROL
  double max_overlap(double m, double, double v) const { return v * std::sqrt(m / 1e3); }
#endif
  double stiffness_at(double, double) const { return 1e3; }
};

int main() {
  grains::ContactModel<Spring, grains::contact::Undamped> law;
  law.validate();
}
