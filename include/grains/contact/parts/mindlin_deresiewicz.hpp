#pragma once
// grains::contact::MindlinDeresiewicz: the tangential force of Ferraz, Eq. 7-8 (Mindlin &
// Deresiewicz, J. Appl. Mech. 20, 327 (1953)): F_t = -mu |F_n| [1 - (1 - s/s_max)^{3/2}] s/|s|,
// s = |s| the tangential displacement, held at s_max while sliding (F_t = mu |F_n|), with
// s_max = 3 mu F_n / (16 G* a) = mu d (2 - nu) / (2 (1 - nu)) at gross sliding under constant
// normal load (Di Renzo & Di Maio, Chem. Eng. Sci. 59, 525 (2004), doi:10.1016/j.ces.2003.09.037),
// so that the initial stiffness is Mindlin's k_t = 8 G* sqrt(R* d). Stored energy
// U_t = mu |F_n| [s - 2/5 s_max (1 - (1 - s/s_max)^{5/2})]. While sticking, a damping -c_t v_t
// (not in the paper: without it a resting contact rings for ever) with the normal damping's form
// at stiffness k_t, capped so that |F_t| <= mu |F_n|. Needs a normal part with a Poisson ratio
// (Hertz). A part of grains::ContactModel. Validity: Hertzian contacts, monotonic loading.
#include <cmath>
#include <grains/contact/part_types.hpp>
#include <grains/core/simd.hpp>
#include <limits>
#include <stdexcept>

namespace grains::contact {

struct MindlinDeresiewicz {
  double friction = 0.0;  ///< mu (gamma_t of Eq. 7), in [0, 1e6]

  void validate() const {
    // mu is dimensionless; past 1e6 nothing slides in any scene, while mu F_n and s_max head for
    // overflow (mu = 1.8e308 made NaN energies).
    if (!(friction >= 0.0) || !(friction <= 1e6))
      throw std::invalid_argument(
          "grains::contact::MindlinDeresiewicz: friction (mu) must lie in [0, 1e6] (1e6 "
          "already never slides), got " +
          message_number(friction));
  }
  template <class A>
  void checkpoint(A& a) const {
    a.param("friction", friction);
  }
  /// Two materials (grains::Materials): the mean friction (a convention; docs/contacts.md); the
  /// stiffness follows the Hertz part's mixed G*.
  static MindlinDeresiewicz mix(const MindlinDeresiewicz& a, const MindlinDeresiewicz& b) {
    return {pair_mean(a.friction, b.friction)};
  }

  struct Prepared {
    double mu = 0.0;
    double slide_factor = 0.0;        ///< s_max / d = mu (2 - nu) / (2 (1 - nu))
    double tangential_damping = 0.0;  ///< c_t / c_n
    bool active() const { return mu > 0.0; }

    template <class V>
    [[gnu::always_inline]] Tangential<V> force(const TangentialInput<V>& in) const {
      using simd::select, simd::sqrt;
      V sx = in.sx, sy = in.sy, sz = in.sz;
      // s_max below the smallest normal double (mu = 1e-300, or a first touch one rounding deep):
      // the Coulomb limit is then as good as 0, and 1 / s_max taken as 0 keeps the force finite.
      const V s_max = slide_factor * in.overlap;
      const auto resolved = s_max >= std::numeric_limits<double>::min();
      const V inv_s_max = select(resolved, 1.0 / select(resolved, s_max, V(1.0)), V(0.0));
      const V limit = mu * in.normal_force;
      const V len2 = sx * sx + sy * sy + sz * sz;
      const V len = sqrt(len2);
      const auto sliding = len2 >= s_max * s_max;  // then len >= s_max > 0
      // Sticking: Eq. 7 plus the damping, capped at Coulomb (w = 0 while sliding only keeps the
      // unused root real).
      const V w = select(sliding, V(0.0), 1.0 - len * inv_s_max);
      const V inv_len = select(len > 0.0, 1.0 / select(len > 0.0, len, V(1.0)), V(0.0));
      const V w_half = sqrt(w);
      const V spring = limit * (1.0 - w * w_half) * inv_len;
      const V u_stick = limit * (len - 0.4 * s_max * (1.0 - w * w * w_half));
      const V damp = tangential_damping * in.damping;
      const V gx = -spring * sx - damp * in.vx, gy = -spring * sy - damp * in.vy,
              gz = -spring * sz - damp * in.vz;
      const V g2 = gx * gx + gy * gy + gz * gz;
      const auto capped = g2 > limit * limit;
      V cap(1.0);
      if (simd::any(capped)) cap = select(capped, limit / sqrt(select(capped, g2, V(1.0))), V(1.0));
      // Gross sliding: the displacement held at the limit, the Coulomb force along it.
      const V hold = select(sliding, s_max * inv_len, V(1.0));
      sx *= hold;
      sy *= hold;
      sz *= hold;
      const V slide = -limit * inv_s_max;
      return {select(sliding, slide * sx, cap * gx),
              select(sliding, slide * sy, cap * gy),
              select(sliding, slide * sz, cap * gz),
              sx,
              sy,
              sz,
              select(sliding, 0.6 * limit * s_max, u_stick)};
    }
  };
  template <class Normal, class Damping>
  Prepared prepared(const Normal& n, const Damping& d) const {
    const double nu = n.poisson_ratio;
    return {friction, friction * (2.0 - nu) / (2.0 * (1.0 - nu)),
            d.ratio_factor(2.0 * (1.0 - nu) / (2.0 - nu))};
  }
};

}  // namespace grains::contact
