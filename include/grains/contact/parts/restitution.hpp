#pragma once
// grains::contact::Restitution: normal damping set by a restitution coefficient e,
// c = alpha(e) sqrt(m* k_n), with alpha solved for the normal part so that e is what comes out,
// independent of the impact speed (Tsuji, Tanaka, Ishida, Powder Technol. 71, 239 (1992),
// doi:10.1016/0032-5910(92)88030-L, for Hertz; the linear spring-dashpot for Hooke). A part of
// grains::ContactModel. Validity: the normal part's; e = 1 is elastic (c = 0).
#include <cmath>
#include <grains/contact/part_types.hpp>
#include <grains/core/simd.hpp>
#include <stdexcept>
#include <string>

namespace grains::contact {

struct Restitution {
  double restitution = 1.0;  ///< e in (0, 1]
  /// alpha(e) is solved for the clamped normal force (ContactModel refuses clamp_normal_force =
  /// false).
  static constexpr bool solved_for_the_clamp = true;

  void validate() const {
    if (!(restitution > 0.0 && restitution <= 1.0))
      throw std::invalid_argument(
          "grains::contact::Restitution: restitution must lie in (0, 1], got " +
          message_number(restitution));
  }
  template <class A>
  void checkpoint(A& a) const {
    a.param("restitution", restitution);
  }
  std::string detail() const { return ""; }
  /// Two materials (grains::Materials): the mean restitution (a convention; docs/contacts.md).
  static Restitution mix(const Restitution& a, const Restitution& b) {
    return {pair_mean(a.restitution, b.restitution)};
  }

  struct Prepared {
    double alpha = 0.0;
    template <class V, class Mass>
    [[gnu::always_inline]] V coefficient(V stiffness, const Mass& mass) const {
      return alpha * simd::sqrt(mass() * stiffness);
    }
    double ratio_factor(double r) const { return std::sqrt(r); }
  };
  template <class Normal>
  Prepared prepared(const Normal& n) const {
    return {restitution == 1.0 ? 0.0 : n.restitution_factor(restitution)};
  }
};

}  // namespace grains::contact
