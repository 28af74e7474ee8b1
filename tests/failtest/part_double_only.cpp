// GRAINS_EXPECT_ERROR: elastic.*invalid
// A normal part whose elastic() is written for double lanes only is refused where ContactModel
// names it (the lane kernel also runs it on SIMD registers); the control is a template on V.
#include <grains/contact/contact_model.hpp>
#include <grains/contact/parts/none.hpp>

struct Spring {  // a linear spring, k = 1e3 N/m
  static constexpr const char* name = "Spring";
  void validate() const {}
  struct Prepared {
#ifdef GRAINS_FAILTEST_CONTROL
    template <class V>
    grains::contact::Elastic<V> elastic(V d, V) const {
      return {1e3 * d, V(1e3), 500.0 * d * d};
    }
#else
    template <class V>
    grains::contact::Elastic<double> elastic(double d, double) const {
      return {1e3 * d, 1e3, 500.0 * d * d};
    }
#endif
  };
  Prepared prepared() const { return {}; }
  double contact_duration(double m, double, double) const { return 3.14159 * std::sqrt(m / 1e3); }
  double max_overlap(double m, double, double v) const { return v * std::sqrt(m / 1e3); }
  double stiffness_at(double, double) const { return 1e3; }
};

int main() {
  grains::ContactModel<Spring, grains::contact::Undamped> law;
  law.validate();
}
