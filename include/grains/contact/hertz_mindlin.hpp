#pragma once
// grains::HertzMindlin: Hertz normal force with viscoelastic damping and the Mindlin-Deresiewicz
// tangential force, between two primary spheres of different bodies or a sphere and a plane wall
// of the same material.
//
// Normal (Ferraz, Eq. 5; Hertz 1882):
//   F_n = max(0, 4/3 E* sqrt(R*) d^{3/2} + c(d) v_n) n,   E* = Y / (2 (1 - nu^2)),
//   R* = R_i R_j / (R_i + R_j) (R_i for a wall), d the overlap, v_n = -(v_i - v_j) . n > 0 approaching.
//   (4/3 E* sqrt(R*) is the paper's 2/3 E sqrt(R) with E = Y/(1 - nu^2).) Damping, one of:
//   - gamma_n [s] (Eq. 5; Brilliantov et al., Phys. Rev. E 53, 5382 (1996), doi:10.1103/PhysRevE.53.5382):
//       c = gamma_n E sqrt(R* d) = 2 gamma_n E* sqrt(R* d); restitution falls with impact speed.
//   - restitution e in (0, 1] (Tsuji, Tanaka, Ishida, Powder Technol. 71, 239 (1992),
//       doi:10.1016/0032-5910(92)88030-L): c = alpha(e) sqrt(m* k_n), k_n = 2 E* sqrt(R* d); the
//       restitution is then independent of the impact speed and alpha(e) is solved numerically
//       (grains/contact/restitution_damping.hpp) so that the restitution that comes out is e.
//   The clamp at zero removes the tensile force the damping term would give at the end of a
//   contact (cohesion belongs to the long-range policy), in both damping modes.
// Tangential (Ferraz, Eq. 7-8; Mindlin & Deresiewicz, J. Appl. Mech. 20, 327 (1953)):
//   F_t = -mu |F_n| [1 - (1 - |dt|/dt_max)^{3/2}] dt/|dt|,   dt = int v_t dt over the contact,
//   rotated into the current tangent plane each step (length kept), and held at |dt| = dt_max
//   while sliding (F_t = mu |F_n|). The paper leaves dt_max open; Mindlin-Deresiewicz give the
//   tangential displacement at gross sliding under constant normal load as
//     dt_max = 3 mu F_n / (16 G* a) = mu d (2 - nu) / (2 (1 - nu)),  a = sqrt(R* d),
//     1/G* = 2 (2 - nu) / G, G = Y / (2 (1 + nu))
//   (the form compared in Di Renzo & Di Maio, Chem. Eng. Sci. 59, 525 (2004),
//   doi:10.1016/j.ces.2003.09.037). With it the initial tangential stiffness of Eq. 7 is exactly
//   Mindlin's k_t = 8 G* sqrt(R* d).
// Tangential damping (not in the paper; without it a resting contact rings for ever, since Eq. 7
// stores energy without loss below sliding): -c_t v_t while sticking, capped so that |F_t| <= mu
// |F_n|, with the normal law's form at the tangential stiffness k_t = 8 G* sqrt(R* d):
// c_t = gamma_n k_t (Eq. 5 mode; its normal term is gamma_n k_n v_n) or c_t = alpha sqrt(m* k_t)
// (restitution mode, Tsuji et al. 1992). Sliding contacts get the Coulomb force alone.
// Validity: elastic, frictional, non-adhesive spheres of one material, small overlaps (d << R),
// quasi-static contact (impact speeds far below the elastic wave speed sqrt(Y / rho)).
//
// Energy: elastic U = 2/5 F_el d + U_t, U_t the work of Eq. 7 at the present |F_n| and dt_max
// (U_t = mu |F_n| [s - 2/5 dt_max (1 - (1 - s/dt_max)^{5/2})], s = |dt|). Damping work per step is
// the trapezoid of the damping force over the step's normal displacement; the friction term is the
// tangential work (trapezoid) minus the change of U_t, i.e. sliding plus what Eq. 7 does not store.
// Evaluation: one branch-free kernel (both regimes computed, the regime selects), run by the
// simulation over blocks of contacts in SIMD lanes (Prepared::force_lanes) and by force() on one
// lane, so a single contact and a block get the same physics code.
#include <Eigen/Core>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

#include <grains/concepts/contact_law.hpp>
#include <grains/contact/restitution_damping.hpp>
#include <grains/core/time_step_limit.hpp>
#include <grains/core/simd.hpp>

namespace grains {

struct HertzMindlin {
  double young_modulus = 0.0;          ///< Y [Pa], > 0
  double poisson_ratio = 0.0;          ///< nu, in (-1, 0.5)
  double friction = 0.0;               ///< mu (gamma_t of Eq. 7), >= 0
  std::optional<double> gamma_n{};     ///< normal damping time of Eq. 5 [s], >= 0; or give:
  std::optional<double> restitution{}; ///< e in (0, 1], speed independent (Tsuji damping)
  double steps_per_contact = 30.0;     ///< a step may not exceed the fastest contact duration / this
  double rayleigh_fraction = 0.5;      ///< a step may not exceed this fraction of the Rayleigh time
  double damping_resolution = 0.07;    ///< largest c dt / m* allowed (explicit stability: < 2)
  /// Largest predicted Hertz overlap delta_max / R* accepted at the checked impact speed (Hertz is
  /// a small-strain law: 0.1 by default; raise it to accept harder impacts knowingly).
  double max_overlap_ratio = 0.1;

  /// Per-contact memory: tangential displacement and what the energy terms need of the last step.
  struct History {
    double dtx = 0.0, dty = 0.0, dtz = 0.0;  ///< tangential displacement [m], world frame
    double ftx = 0.0, fty = 0.0, ftz = 0.0;  ///< tangential force of the last step [N]
    double damping = 0.0;     ///< normal damping force of the last step [N]
    double tangential_energy = 0.0;  ///< U_t of the last step [J]
    double approach_speed = 0.0;     ///< v_n of the last step [m/s]
    double started = 0.0;            ///< 0 on the contact's first step, then 1
  };

  /// Its parameters (compared on load) and state, for checkpoints (grains/io/checkpoint.hpp).
  template <class Archive>
  void checkpoint(Archive& a) const {
    a.param("young_modulus", young_modulus);
    a.param("poisson_ratio", poisson_ratio);
    a.param("friction", friction);
    a.param("gamma_n", gamma_n);
    a.param("restitution", restitution);
    a.param("steps_per_contact", steps_per_contact);
    a.param("rayleigh_fraction", rayleigh_fraction);
    a.param("damping_resolution", damping_resolution);
    a.param("max_overlap_ratio", max_overlap_ratio);
  }

  void validate() const {
    auto fail = [](const std::string& what) {
      throw std::invalid_argument("grains::HertzMindlin: " + what);
    };
    if (!(young_modulus > 0.0) || !std::isfinite(young_modulus))
      fail("young_modulus must be positive and finite [Pa], got " + num(young_modulus));
    if (!(poisson_ratio > -1.0 && poisson_ratio < 0.5))
      fail("poisson_ratio must lie in (-1, 0.5), got " + num(poisson_ratio));
    // mu is dimensionless; past 1e6 nothing slides in any scene, while mu F_n and the sliding
    // distance mu (2 - nu) / (2 (1 - nu)) delta head for overflow (mu = 1.8e308 made NaN energies).
    if (!(friction >= 0.0) || !(friction <= 1e6))
      fail("friction (mu) must lie in [0, 1e6] (1e6 already never slides), got " + num(friction));
    if (gamma_n.has_value() == restitution.has_value())
      fail("give the normal damping either as gamma_n [s] (Eq. 5) or as restitution e in (0, 1] "
           "(restitution = 1 for elastic contacts), not both and not neither");
    if (gamma_n && (!(*gamma_n >= 0.0) || !std::isfinite(*gamma_n)))
      fail("gamma_n must be finite and >= 0 [s], got " + num(*gamma_n));
    if (restitution && !(*restitution > 0.0 && *restitution <= 1.0))
      fail("restitution must lie in (0, 1], got " + num(*restitution));
    if (!(steps_per_contact >= 1.0) || !std::isfinite(steps_per_contact))
      fail("steps_per_contact must be finite and >= 1, got " + num(steps_per_contact));
    if (!(rayleigh_fraction > 0.0) || !std::isfinite(rayleigh_fraction))
      fail("rayleigh_fraction must be positive and finite, got " + num(rayleigh_fraction));
    if (!(damping_resolution > 0.0 && damping_resolution < 2.0))
      fail("damping_resolution (largest c dt / m*) must lie in (0, 2), got " + num(damping_resolution));
    if (!(max_overlap_ratio > 0.0) || !std::isfinite(max_overlap_ratio))
      fail("max_overlap_ratio (largest delta_max / R*) must be positive and finite, got " + num(max_overlap_ratio));
  }

  /// Refuses an impact this law cannot model: the elastic Hertz overlap delta_max at the scale's
  /// impact speed, for the heaviest body on the smallest sphere (sphere-sphere: m* = m / 2,
  /// R* = r / 2; sphere-wall: m, r), against max_overlap_ratio R*. No time step cures it.
  void check_impact(const ContactScale& s) const {
    if (!(s.max_speed > 0.0)) return;
    for (int wall = 0; wall < 2; ++wall) {
      const double m = wall ? s.max_mass : 0.5 * s.max_mass, r = wall ? s.min_radius : 0.5 * s.min_radius;
      const double dm = elastic_max_overlap(m, r, s.max_speed);
      if (!(dm <= max_overlap_ratio * r))
        throw ImpactBeyondModel("impact beyond the Hertz small-strain model: at " + num(s.max_speed) +
                                " m/s the predicted " + (wall ? "sphere-wall" : "sphere-sphere") +
                                " overlap is delta_max = " + num(dm) + " m = " + num(dm / r) + " R* (R* = " +
                                num(r) + " m, m* = " + num(m) + " kg), above HertzMindlin::max_overlap_ratio = " +
                                num(max_overlap_ratio) + "; lower the impact speed, or raise max_overlap_ratio "
                                "to accept it knowingly");
    }
  }

  /// E* = Y / (2 (1 - nu^2)) [Pa] of two bodies (or a body and a wall) of this material.
  double effective_modulus() const { return young_modulus / (2.0 * (1.0 - poisson_ratio * poisson_ratio)); }
  /// G = Y / (2 (1 + nu)) [Pa].
  double shear_modulus() const { return young_modulus / (2.0 * (1.0 + poisson_ratio)); }
  /// Tsuji coefficient alpha (0 in the gamma_n mode).
  double tsuji_alpha() const { return restitution ? contact::tsuji_alpha_for_restitution(*restitution) : 0.0; }

  /// The law with its material constants precomputed, for the contact loop.
  struct Prepared {
    double hertz = 0.0;          ///< 4/3 E* [Pa]
    double gamma_e = 0.0;        ///< 2 gamma_n E* [Pa s] (Eq. 5 mode)
    double tsuji = 0.0;          ///< alpha sqrt(2 E*) [Pa^1/2] (restitution mode)
    double mu = 0.0;
    double slide_factor = 0.0;   ///< dt_max / d = mu (2 - nu) / (2 (1 - nu))
    double tangential_damping = 0.0;  ///< c_t / c_n
    bool eq5 = false;

    /// Lane-wise evaluation of a block of contacts (the simulation's contact pass): one kernel
    /// without branches, instantiated for SIMD lanes and for the remainder lane by lane. Every
    /// quantity of both the sticking and the sliding regime is computed and the regime selects;
    /// the damping mode and whether there is friction are fixed per call.
    void force_lanes(const ContactLanes& c, double dt) const {
      modes([&]<bool Eq5, bool Friction>() {
        simd::lanewise(c.size, [&]<class V>(std::size_t k) { lane<V, Eq5, Friction>(c, k, dt); });
      });
    }

    /// One contact alone: the lane kernel on one lane.
    ContactForce force(const ContactPoint& p, History& h, double dt) const {
      const double nx = p.normal.x(), ny = p.normal.y(), nz = p.normal.z();
      const double vx = p.relative_velocity.x(), vy = p.relative_velocity.y(), vz = p.relative_velocity.z();
      ContactForce out;
      double fx, fy, fz;
      auto columns = std::bit_cast<std::array<double, sizeof(History) / sizeof(double)>>(h);
      const ContactLanes one{1, &nx, &ny, &nz, &p.overlap, &p.effective_radius, &p.effective_mass,
                             &vx, &vy, &vz, &fx, &fy, &fz, &out.elastic_energy,
                             &out.damping_dissipated, &out.friction_dissipated, columns.data(), 1};
      modes([&]<bool Eq5, bool Friction>() { lane<double, Eq5, Friction>(one, 0, dt); });
      h = std::bit_cast<History>(columns);
      out.force = Eigen::Vector3d(fx, fy, fz);
      return out;
    }

   private:
    /// f.template operator()<Eq5, Friction>() for this law's damping mode and friction.
    template <class F>
    [[gnu::always_inline]] inline void modes(F&& f) const {
      if (eq5) {
        if (mu > 0.0) f.template operator()<true, true>();
        else f.template operator()<true, false>();
      } else {
        if (mu > 0.0) f.template operator()<false, true>();
        else f.template operator()<false, false>();
      }
    }

    /// Contacts k ... k + width<V> - 1.
    template <class V, bool Eq5, bool Friction>
    [[gnu::always_inline]] inline void lane(const ContactLanes& c, std::size_t k, double dt) const {
      using simd::load, simd::store, simd::select, simd::sqrt;
      // This contact's history, updated in place.
      double* const h_started = history_column<&History::started>(c, k);
      double* const h_approach_speed = history_column<&History::approach_speed>(c, k);
      double* const h_damping = history_column<&History::damping>(c, k);
      double* const h_dtx = history_column<&History::dtx>(c, k);
      double* const h_dty = history_column<&History::dty>(c, k);
      double* const h_dtz = history_column<&History::dtz>(c, k);
      double* const h_ftx = history_column<&History::ftx>(c, k);
      double* const h_fty = history_column<&History::fty>(c, k);
      double* const h_ftz = history_column<&History::ftz>(c, k);
      double* const h_tangential_energy = history_column<&History::tangential_energy>(c, k);
      const V nx = load<V>(c.nx + k), ny = load<V>(c.ny + k), nz = load<V>(c.nz + k);
      const V d = load<V>(c.overlap + k);
      const V vx = load<V>(c.vx + k), vy = load<V>(c.vy + k), vz = load<V>(c.vz + k);
      const V a = sqrt(load<V>(c.effective_radius + k) * d);  // contact radius [m]
      const V f_el = hertz * a * d;
      const V vn = -(vx * nx + vy * ny + vz * nz);
      // The simulation hands over the half-step velocity v(t - dt/2); the damping force belongs
      // to v(t), extrapolated linearly from the last two half steps (second order; the lagged
      // velocity alone makes the restitution first-order wrong in dt).
      const V vn_now = select(load<V>(h_started) != 0.0, 1.5 * vn - 0.5 * load<V>(h_approach_speed), vn);
      store(h_approach_speed, vn);
      store(h_started, V(1.0));
      V cd;
      if constexpr (Eq5) cd = gamma_e * a;
      else cd = tsuji * sqrt(load<V>(c.effective_mass + k) * a);
      const V fn_raw = f_el + cd * vn_now;
      const V fn = select(fn_raw < 0.0, V(0.0), fn_raw);
      const V f_d = fn - f_el;
      store(c.damping_dissipated + k, V(0.5 * (load<V>(h_damping) + f_d) * vn * dt));
      store(h_damping, f_d);
      V u_t(0.0), ftx(0.0), fty(0.0), ftz(0.0);
      if constexpr (Friction) {
        // History into the current tangent plane, its length kept: scale by sqrt(1 + x),
        // x = sn^2 / proj2, which the normal's turn per step keeps tiny (the series is exact to
        // rounding for x < 1e-5; the root only when a lane needs it). proj2 = 0 means s = 0,
        // which no scale changes.
        const V hx = load<V>(h_dtx), hy = load<V>(h_dty), hz = load<V>(h_dtz);
        const V sn = hx * nx + hy * ny + hz * nz;
        V sx = hx - sn * nx, sy = hy - sn * ny, sz = hz - sn * nz;
        const V proj2 = sx * sx + sy * sy + sz * sz;
        const V x = sn * sn / select(proj2 > 0.0, proj2, V(1.0));
        const auto small_turn = x < 1e-5;
        V turn = 1.0 + x * (0.5 - 0.125 * x);
        if (!simd::all(small_turn)) [[unlikely]]
          turn = select(small_turn, turn, sqrt(1.0 + x));
        const V vtx = vx + vn * nx, vty = vy + vn * ny, vtz = vz + vn * nz;
        sx = sx * turn + dt * vtx;
        sy = sy * turn + dt * vty;
        sz = sz * turn + dt * vtz;
        // s_max falls below the smallest normal double (1 / s_max overflows) for mu delta that
        // small (mu = 1e-300, or a first touch one rounding deep): the Coulomb limit is then as
        // good as 0, and taking 1 / s_max as 0 makes the tangential force 0 instead of NaN.
        const V s_max = slide_factor * d;
        const auto resolved = s_max >= std::numeric_limits<double>::min();
        const V inv_s_max = select(resolved, 1.0 / select(resolved, s_max, V(1.0)), V(0.0));
        const V limit = mu * fn;
        const V len2 = sx * sx + sy * sy + sz * sz;
        const V len = sqrt(len2);
        const auto sliding = len2 >= s_max * s_max;  // then len >= s_max > 0
        // Sticking: Eq. 7 plus the tangential damping, capped at Coulomb (w = 0 while sliding
        // only keeps the unused root real).
        const V w = select(sliding, V(0.0), 1.0 - len * inv_s_max);
        const V inv_len = select(len > 0.0, 1.0 / select(len > 0.0, len, V(1.0)), V(0.0));
        const V w_half = sqrt(w);
        const V spring = limit * (1.0 - w * w_half) * inv_len;
        const V u_stick = limit * (len - 0.4 * s_max * (1.0 - w * w * w_half));
        const V damp = tangential_damping * cd;
        const V gx = -spring * sx - damp * vtx, gy = -spring * sy - damp * vty, gz = -spring * sz - damp * vtz;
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
        ftx = select(sliding, slide * sx, cap * gx);
        fty = select(sliding, slide * sy, cap * gy);
        ftz = select(sliding, slide * sz, cap * gz);
        u_t = select(sliding, 0.6 * limit * s_max, u_stick);
        const V work = 0.5 * ((load<V>(h_ftx) + ftx) * vx + (load<V>(h_fty) + fty) * vy +
                              (load<V>(h_ftz) + ftz) * vz) * dt;
        store(c.friction_dissipated + k, V(-work - (u_t - load<V>(h_tangential_energy))));
        store(h_tangential_energy, u_t);
        store(h_dtx, sx);
        store(h_dty, sy);
        store(h_dtz, sz);
        store(h_ftx, ftx);
        store(h_fty, fty);
        store(h_ftz, ftz);
      } else {
        store(c.friction_dissipated + k, V(0.0));
      }
      store(c.fx + k, V(fn * nx + ftx));
      store(c.fy + k, V(fn * ny + fty));
      store(c.fz + k, V(fn * nz + ftz));
      store(c.elastic_energy + k, V(0.4 * f_el * d + u_t));
    }

   public:
  };

  Prepared prepared() const {
    validate();
    Prepared k;
    const double es = effective_modulus();
    k.hertz = 4.0 / 3.0 * es;
    k.eq5 = gamma_n.has_value();
    k.gamma_e = gamma_n ? 2.0 * *gamma_n * es : 0.0;
    k.tsuji = tsuji_alpha() * std::sqrt(2.0 * es);
    k.mu = friction;
    k.slide_factor = friction * (2.0 - poisson_ratio) / (2.0 * (1.0 - poisson_ratio));
    const double stiffness_ratio = 2.0 * (1.0 - poisson_ratio) / (2.0 - poisson_ratio);  // k_t / k_n
    k.tangential_damping = gamma_n ? stiffness_ratio : std::sqrt(stiffness_ratio);
    return k;
  }

  /// Convenience for single evaluations; the simulation caches prepared() instead.
  ContactForce force(const ContactPoint& p, History& h, double dt) const { return prepared().force(p, h, dt); }

  /// Hertz contact duration of an elastic impact, 2.868 (m*^2 / (R* E*^2 v))^{1/5} [s].
  double contact_duration(double effective_mass, double effective_radius, double speed) const {
    const double es = effective_modulus();
    return 2.868 * std::pow(effective_mass * effective_mass / (effective_radius * es * es * speed), 0.2);
  }
  /// Largest overlap of an elastic impact, (15 m* v^2 / (16 E* sqrt(R*)))^{2/5} [m].
  double elastic_max_overlap(double effective_mass, double effective_radius, double speed) const {
    return std::pow(15.0 * effective_mass * speed * speed /
                        (16.0 * effective_modulus() * std::sqrt(effective_radius)), 0.4);
  }
  /// Rayleigh time pi R sqrt(rho / G) / (0.1631 nu + 0.8766) [s] (Thornton; see docs/contacts.md).
  double rayleigh_time(double radius, double density) const {
    return M_PI * radius * std::sqrt(density / shear_modulus()) / (0.1631 * poisson_ratio + 0.8766);
  }

  /// The step the law tolerates: the tightest of the contact duration at the fastest impact
  /// (/ steps_per_contact), the Rayleigh time (x rayleigh_fraction) and the damping limit
  /// damping_resolution m* / c, c taken at the elastic maximum overlap (an upper bound of the
  /// damped one). An explicit step is unstable beyond 2 m*/c; the default 0.07 keeps the
  /// restitution within 1 % of the requested e (docs/contacts.md). Pairs of the lightest bodies
  /// with the largest spheres and walls are both checked.
  TimeStepLimit time_step_limit(const ContactScale& s) const {
    validate();
    TimeStepLimit best;
    const double es = effective_modulus();
    const double alpha = tsuji_alpha();
    {
      const double t_r = rayleigh_time(s.min_radius, s.min_density);
      best = tighter(best, {"Rayleigh time x " + num(rayleigh_fraction), rayleigh_fraction * t_r,
                            "t_R = " + num(t_r) + " s for R = " + num(s.min_radius) + " m, rho = " +
                                num(s.min_density) + " kg/m^3"});
    }
    if (s.max_speed > 0.0) {
      for (int wall = 0; wall < 2; ++wall) {
        const double m = wall ? s.min_mass : 0.5 * s.min_mass;
        const double r = wall ? s.max_radius : 0.5 * s.max_radius;
        const char* what = wall ? "sphere-wall" : "sphere-sphere";
        const double t_c = contact_duration(m, r, s.max_speed);
        best = tighter(best, {"Hertz contact duration / " + num(steps_per_contact), t_c / steps_per_contact,
                              std::string(what) + " t_c = " + num(t_c) + " s at impact speed " +
                                  num(s.max_speed) + " m/s, m* = " + num(m) + " kg, R* = " + num(r) + " m"});
        const double dm = elastic_max_overlap(m, r, s.max_speed);
        const double a = std::sqrt(r * dm);
        const double c = gamma_n ? 2.0 * *gamma_n * es * a : alpha * std::sqrt(m * 2.0 * es * a);
        if (c > 0.0) {
          const double lim = damping_resolution * m / c;
          best = tighter(best, {"damping limit " + num(damping_resolution) + " m*/c (explicit stability needs < 2 m*/c)", lim,
                                std::string(what) + " c = " + num(c) + " kg/s at overlap " + num(dm) +
                                    " m, m* = " + num(m) + " kg" +
                                    (gamma_n ? ", gamma_n = " + num(*gamma_n) + " s" : std::string())});
        }
      }
    }
    return best;
  }

 private:
  static std::string num(double v) { return message_number(v); }
};

static_assert(ContactLaw<HertzMindlin>);

}  // namespace grains
