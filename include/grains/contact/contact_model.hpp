#pragma once
// grains::ContactModel<Normal, Damping, Tangential, Rolling, Twisting>: a contact law assembled
// from parts — a normal elastic force (contact/parts/hertz.hpp, hooke.hpp), a normal damping
// (viscous.hpp = Eq. 5's gamma_n, restitution.hpp = a restitution coefficient, none.hpp), a
// tangential force (mindlin_deresiewicz.hpp = Eq. 7-8, coulomb_spring.hpp = linear spring +
// Coulomb, none.hpp) and optional couples (rolling_constant_torque.hpp, rolling_spring_dashpot.hpp,
// twisting_spring_dashpot.hpp; none.hpp's NoRolling, NoTwisting by default). The
// model does the work every law shares, once (docs/contacts.md, "Contact models from parts"):
//
// - Normal force F_n = max(0, F_el(d) + c v_n) n (the clamp keeps the damping from pulling at the
//   end of a contact; cohesion belongs to the long-range policy or to a normal part that may pull:
//   for one, grains::may_pull, the clamp is max(min(F_el, 0), F_el + c v_n), which cuts the
//   damping's pull and never the part's own), or with clamp_normal_force =
//   false F_el + c v_n as Eq. 5 is printed (the damping may pull), with v_n at time t extrapolated
//   from the two last half-step velocities, 1.5 v(t - dt/2) - 0.5 v(t - 3dt/2) (second order; the
//   lagged v(t - dt/2) alone makes the restitution first-order wrong in dt).
// - The tangential displacement s = int v_t dt is rotated into the current tangent plane each
//   step (its length kept) and integrated; the tangential part turns it into a force and may hold
//   it (gross sliding).
// - Energy: elastic = the parts' stored energies; damping work per step = trapezoid of the damping
//   force over the step's normal displacement; friction = tangential work (trapezoid) minus the
//   change of the stored tangential energy.
// - Masses: the simulation hands m* = m_I m_J / (m_I + m_J) for a pair and m_I for a wall, R* the
//   same way (ContactPoint); the time-step limits check both.
// - Time-step limit: the contact duration of the fastest impact / steps_per_contact (the normal
//   part's), its Rayleigh time x rayleigh_fraction where the part has one, and the damping limit
//   damping_resolution m*/c at the elastic maximum overlap (explicit stability needs c dt / m* < 2;
//   0.07 keeps a restitution within 1 %).
// - Impacts whose elastic maximum overlap exceeds max_overlap_ratio R* are refused (the normal
//   laws are small-strain laws).
// - Couples (ContactModel<..., Rolling, Twisting>; both default to none, and then no couple code
//   is compiled and the history is ContactHistory): w = omega_i - omega_j splits into the rolling
//   part w_r (tangent plane; v_r = -R* w x n) and the twist rate w . n; the rolling angle
//   int w_r dt turns with the tangent plane as the tangential displacement does, the twist angle
//   is integrated; the parts answer a couple M, applied +M to body i and -M to body j besides
//   the forces' r x F. Their work is the trapezoid of M . w over the step; the stored part is
//   elastic energy, the rest is dissipated (the friction term). Each part states its own
//   time-step limit (checked with the others), its state lives in the contact's history
//   (CoupleHistory: checkpointed with it), and it runs in the SIMD lanes.
//
// What a part provides, and the types it answers in: contact/part_types.hpp (docs/extending.md).
// Validity: what the parts state; contacts between two spheres or a sphere and a plane wall.
#include <Eigen/Core>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/concepts/contact_law.hpp>
#include <grains/concepts/contact_part.hpp>
#include <grains/contact/lane_registers.hpp>
#include <grains/contact/part_types.hpp>
#include <grains/contact/parts/none.hpp>
#include <grains/core/simd.hpp>
#include <grains/core/time_step_limit.hpp>
#include <grains/passes/contact_passes.hpp>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace grains {

namespace contact {

/// Per-contact memory of a ContactModel (doubles only: the lane kernel keeps it as columns).
struct ContactHistory {
  double dtx = 0.0, dty = 0.0, dtz = 0.0;  ///< tangential displacement [m], world frame
  double ftx = 0.0, fty = 0.0, ftz = 0.0;  ///< tangential force of the last step [N]
  double damping = 0.0;                    ///< normal damping force of the last step [N]
  double tangential_energy = 0.0;          ///< stored tangential energy of the last step [J]
  double approach_speed = 0.0;             ///< v_n of the last step [m/s]
  double started = 0.0;                    ///< 0 on the contact's first step, then 1
};

/// Per-contact memory of a ContactModel with a rolling or twisting part: ContactHistory's fields
/// (in the same columns: the base comes first) and the couples'.
struct CoupleHistory : ContactHistory {
  double rolling_x = 0.0, rolling_y = 0.0, rolling_z = 0.0;  ///< rolling angle [rad], world frame
  double twist = 0.0;                                        ///< twist angle [rad]
  double mx = 0.0, my = 0.0, mz = 0.0;  ///< couple on body i of the last step [N m]
  double couple_energy = 0.0;           ///< stored rolling and twisting energy of the last step [J]
};

/// Three lanes of a vector.
template <class V>
struct Lanes3 {
  V x, y, z;
};

/// A history vector h turned into the current tangent plane (normal n), its length kept, then
/// advanced by the step's rate: h' = P(h) turn + dt u. The projection P(h) is scaled by
/// turn = sqrt(1 + x), x = sn^2 / proj2, which the normal's turn per step keeps tiny (the series
/// is exact to rounding for x < 1e-5; the root only when a lane needs it). proj2 = 0 means h = 0
/// (or h along n), which no scale changes. The tangential displacement and the rolling angle both
/// turn so. One expression, P(h) turn + dt u, so that its rounding (and the fused multiply-adds
/// the compiler forms) is that of the tangential update before the couples shared it.
template <class V>
[[gnu::always_inline]] inline Lanes3<V> into_tangent_plane(const V& hx, const V& hy, const V& hz,
                                                           const V& nx, const V& ny, const V& nz,
                                                           const V& dt, const V& ux, const V& uy,
                                                           const V& uz) {
  using simd::select, simd::sqrt;
  const V sn = hx * nx + hy * ny + hz * nz;
  const V sx = hx - sn * nx, sy = hy - sn * ny, sz = hz - sn * nz;
  const V proj2 = sx * sx + sy * sy + sz * sz;
  const V x = sn * sn / select(proj2 > 0.0, proj2, V(1.0));
  const auto small_turn = x < 1e-5;
  V turn = 1.0 + x * (0.5 - 0.125 * x);
  if (!simd::all(small_turn)) [[unlikely]]
    turn = select(small_turn, turn, sqrt(1.0 + x));
  return {sx * turn + dt * ux, sy * turn + dt * uy, sz * turn + dt * uz};
}

/// Contacts k ... k + width<V> - 1 of c, with prepared parts n, d, t (t: Frictionless::Prepared
/// for no tangential force), rolling and twisting (NoRolling::Prepared, NoTwisting::Prepared for
/// none: no couple code is compiled, and c's couple pointers are not read); Clamp: the normal force
/// clamped at zero (Pull, a normal part that may pull: at min(F_el, 0), so that only the damping's
/// pull is cut, and the tangential part and the couples take |F_n|, as unclamped); Implicit: the
/// normal damping left to the Simulation's implicit solve (the normal force here is elastic; the
/// tangential limit takes the last step's damping force, kept in the history, where clamped and
/// the damping part does not say elastic_friction_limit, else F_el alone; the tangential damping,
/// which stays explicit, is capped at c dt / m* = tangential_cap: ContactModel::damping_resolution,
/// the bound every explicit damping obeys. m* is the pair's translational effective mass; at an
/// off-centre contact the bodies' rotation lowers the effective mass by a factor 1 + m (r x t)^2 /
/// I (about 3.7 for the paper's triplet), so c dt / m* = 1 is past explicit stability there
/// (docs/contacts.md, "Stiff damping").
template <class V, bool Clamp, bool Implicit, bool Pull = false, class N, class D, class T, class R,
          class W>
[[gnu::always_inline]] inline void model_lane(const N& n, const D& damping, const T& t,
                                              const R& rolling, const W& twisting,
                                              const ContactLanes& c, std::size_t k, double dt,
                                              double tangential_cap = 0.0) {
  constexpr bool has_rolling = !std::is_same_v<R, NoRolling::Prepared>;
  constexpr bool has_twisting = !std::is_same_v<W, NoTwisting::Prepared>;
  using simd::load, simd::store, simd::select, simd::sqrt;
  using H = ContactHistory;
  double* const h_started = history_column<&H::started>(c, k);
  double* const h_approach_speed = history_column<&H::approach_speed>(c, k);
  double* const h_damping = history_column<&H::damping>(c, k);
  const V nx = load<V>(c.nx + k), ny = load<V>(c.ny + k), nz = load<V>(c.nz + k);
  const V d = load<V>(c.overlap + k);
  const V vx = load<V>(c.vx + k), vy = load<V>(c.vy + k), vz = load<V>(c.vz + k);
  const Elastic<V> el = n.template elastic<V>(d, load<V>(c.effective_radius + k));
  V fn_for_limit;  // the normal force Eq. 7's Coulomb limit takes
  const V vn = -(vx * nx + vy * ny + vz * nz);
  const V vn_now =
      select(load<V>(h_started) != 0.0, 1.5 * vn - 0.5 * load<V>(h_approach_speed), vn);
  store(h_approach_speed, vn);
  store(h_started, V(1.0));
  V cd =
      damping.template coefficient<V>(el.stiffness, [&] { return load<V>(c.effective_mass + k); });
  V fn;
  if constexpr (Implicit) {
    fn = el.force;  // the damping's impulse comes from the solve, which also counts its work
    // Eq. 7's Coulomb limit: clamped, the paper's |F_n| = F_el + F_d with the last step's damping
    // force (the solve's, kept in the history; Viscous::elastic_friction_limit: F_el alone);
    // unclamped, F_el alone, because there the lagged total closed a friction loop of gain > 1
    // (friction -> torque -> the solve's normal impulses -> a larger limit; docs/contacts.md).
    V f_limit = el.force;
    if constexpr (Clamp) {
      bool total = true;
      if constexpr (requires { damping.elastic_friction_limit; })
        total = !damping.elastic_friction_limit;
      if (total) f_limit = el.force + load<V>(h_damping);
    }
    fn_for_limit = Clamp ? select(f_limit < 0.0, V(0.0), f_limit) : f_limit;
    store(c.damping_dissipated + k, V(0.0));
    const V cap = load<V>(c.effective_mass + k) * (tangential_cap / dt);
    cd = select(cd < cap, cd, cap);  // for the tangential damping only
  } else {
    const V fn_raw = el.force + cd * vn_now;
    if constexpr (Clamp && Pull) {
      const V floor = select(el.force < 0.0, el.force, V(0.0));  // min(F_el, 0)
      fn = select(fn_raw < floor, floor, fn_raw);
    } else {
      fn = Clamp ? select(fn_raw < 0.0, V(0.0), fn_raw) : fn_raw;
    }
    const V f_d = fn - el.force;
    store(c.damping_dissipated + k, V(0.5 * (load<V>(h_damping) + f_d) * vn * dt));
    store(h_damping, f_d);
    fn_for_limit = fn;
  }
  V u_t(0.0), ftx(0.0), fty(0.0), ftz(0.0);
  const auto abs_fn = [&] {  // Eq. 7's |F_n|, which the couples' limits take too
    return Clamp && !Pull ? fn_for_limit
                          : select(fn_for_limit < 0.0, V(-fn_for_limit), fn_for_limit);
  };
  if constexpr (!std::is_same_v<T, Frictionless::Prepared>) {
    double* const h_dtx = history_column<&H::dtx>(c, k);
    double* const h_dty = history_column<&H::dty>(c, k);
    double* const h_dtz = history_column<&H::dtz>(c, k);
    double* const h_ftx = history_column<&H::ftx>(c, k);
    double* const h_fty = history_column<&H::fty>(c, k);
    double* const h_ftz = history_column<&H::ftz>(c, k);
    double* const h_tangential_energy = history_column<&H::tangential_energy>(c, k);
    // History into the current tangent plane (its length kept), then integrated.
    const V vtx = vx + vn * nx, vty = vy + vn * ny, vtz = vz + vn * nz;
    const Lanes3<V> h = into_tangent_plane(load<V>(h_dtx), load<V>(h_dty), load<V>(h_dtz), nx, ny,
                                           nz, V(dt), vtx, vty, vtz);
    const V sx = h.x, sy = h.y, sz = h.z;
    const V fn_abs = abs_fn();
    const Tangential<V> tf =
        t.template force<V>({sx, sy, sz, vtx, vty, vtz, fn_abs, d, el.stiffness, cd});
    ftx = tf.fx;
    fty = tf.fy;
    ftz = tf.fz;
    u_t = tf.energy;
    const V work =
        0.5 *
        ((load<V>(h_ftx) + ftx) * vx + (load<V>(h_fty) + fty) * vy + (load<V>(h_ftz) + ftz) * vz) *
        dt;
    store(c.friction_dissipated + k, V(-work - (u_t - load<V>(h_tangential_energy))));
    store(h_tangential_energy, u_t);
    store(h_dtx, tf.sx);
    store(h_dty, tf.sy);
    store(h_dtz, tf.sz);
    store(h_ftx, ftx);
    store(h_fty, fty);
    store(h_ftz, ftz);
  } else {
    store(c.friction_dissipated + k, V(0.0));
  }
  store(c.fx + k, V(fn * nx + ftx));
  store(c.fy + k, V(fn * ny + fty));
  store(c.fz + k, V(fn * nz + ftz));
  if constexpr (has_rolling || has_twisting) {
    // The couples: w = omega_i - omega_j, its part along n twists, the rest rolls. Their work
    // on the bodies is M . omega_i - M . omega_j = M . w (trapezoid over the step, as the
    // tangential force's); what the springs do not store is dissipated (the friction term).
    using CH = CoupleHistory;
    double* const h_mx = history_column<&CH::mx>(c, k);
    double* const h_my = history_column<&CH::my>(c, k);
    double* const h_mz = history_column<&CH::mz>(c, k);
    double* const h_energy = history_column<&CH::couple_energy>(c, k);
    const V wx = load<V>(c.wix + k) - load<V>(c.wjx + k);
    const V wy = load<V>(c.wiy + k) - load<V>(c.wjy + k);
    const V wz = load<V>(c.wiz + k) - load<V>(c.wjz + k);
    const V wn = wx * nx + wy * ny + wz * nz;
    const V r = load<V>(c.effective_radius + k), m = load<V>(c.effective_mass + k);
    const V fn_abs = abs_fn();
    V mx(0.0), my(0.0), mz(0.0), u_c(0.0);
    if constexpr (has_rolling) {
      double* const h_rx = history_column<&CH::rolling_x>(c, k);
      double* const h_ry = history_column<&CH::rolling_y>(c, k);
      double* const h_rz = history_column<&CH::rolling_z>(c, k);
      const V rx = wx - wn * nx, ry = wy - wn * ny, rz = wz - wn * nz;
      const Lanes3<V> a = into_tangent_plane(load<V>(h_rx), load<V>(h_ry), load<V>(h_rz), nx, ny,
                                             nz, V(dt), rx, ry, rz);
      const Rolling<V> out = rolling.template couple<V>(
          {a.x, a.y, a.z, rx, ry, rz, -r * (wy * nz - wz * ny), -r * (wz * nx - wx * nz),
           -r * (wx * ny - wy * nx), r, m, fn_abs, d, el.stiffness, cd, dt});
      mx = out.mx;
      my = out.my;
      mz = out.mz;
      u_c = out.energy;
      store(h_rx, out.sx);
      store(h_ry, out.sy);
      store(h_rz, out.sz);
    }
    if constexpr (has_twisting) {
      double* const h_twist = history_column<&CH::twist>(c, k);
      const Twisting<V> out = twisting.template couple<V>(
          {V(load<V>(h_twist) + dt * wn), wn, r, m, fn_abs, d, el.stiffness, cd, dt});
      mx = mx + out.couple * nx;
      my = my + out.couple * ny;
      mz = mz + out.couple * nz;
      u_c = u_c + out.energy;
      store(h_twist, out.angle);
    }
    const V work =
        0.5 * ((load<V>(h_mx) + mx) * wx + (load<V>(h_my) + my) * wy + (load<V>(h_mz) + mz) * wz) *
        dt;
    store(c.friction_dissipated + k,
          V(load<V>(c.friction_dissipated + k) - work - (u_c - load<V>(h_energy))));
    store(h_mx, mx);
    store(h_my, my);
    store(h_mz, mz);
    store(h_energy, u_c);
    store(c.mx + k, mx);
    store(c.my + k, my);
    store(c.mz + k, mz);
    store(c.elastic_energy + k, V(el.energy + u_t + u_c));
  } else {
    store(c.elastic_energy + k, V(el.energy + u_t));
  }
}

}  // namespace contact

template <NormalPart Normal, DampingPart<Normal> Damping,
          TangentialPart<Normal, Damping> Tangential = contact::Frictionless,
          RollingPart<Normal, Damping, Tangential> Rolling = contact::NoRolling,
          TwistingPart<Normal, Damping, Tangential> Twisting = contact::NoTwisting>
struct ContactModel {
  Normal normal{};
  Damping damping{};
  Tangential tangential{};
  double steps_per_contact = 30.0;   ///< a step may not exceed the fastest contact duration / this
  double rayleigh_fraction = 0.5;    ///< a step may not exceed this fraction of the Rayleigh time
  double damping_resolution = 0.07;  ///< largest c dt / m* allowed (explicit stability: < 2)
  double max_overlap_ratio = 0.1;    ///< largest predicted elastic overlap / R* accepted
  /// Eq. 5 read with the normal force clamped at zero (true: a contact pushes, never pulls) or as
  /// printed (false: the damping term may pull separating spheres together at the end of a
  /// contact; docs/contacts.md "Two readings of Eq. 5"). With a normal part that may pull
  /// (grains::may_pull) the clamp is at min(F_el, 0): it cuts the damping's pull, not the part's.
  bool clamp_normal_force = true;
  /// The couples (last, so that the members above keep their places in a braced list): a
  /// rolling resistance (contact/parts/rolling_*.hpp) and a twisting resistance
  /// (twisting_spring_dashpot.hpp), each applied +M to body i and -M to body j.
  Rolling rolling{};
  Twisting twisting{};

  /// Whether the law applies couples (any slot not empty): only then is their code compiled.
  static constexpr bool couples = !std::is_same_v<Rolling, contact::NoRolling> ||
                                  !std::is_same_v<Twisting, contact::NoTwisting>;
  using History = std::conditional_t<couples, contact::CoupleHistory, contact::ContactHistory>;

  void validate() const {
    normal.validate();
    damping.validate();
    tangential.validate();
    rolling.validate();
    twisting.validate();
    auto fail = [](const std::string& what) {
      throw std::invalid_argument("grains::ContactModel: " + what);
    };
    if (!(steps_per_contact >= 1.0) || !std::isfinite(steps_per_contact))
      fail("steps_per_contact must be finite and >= 1, got " + num(steps_per_contact));
    if (!(rayleigh_fraction > 0.0) || !std::isfinite(rayleigh_fraction))
      fail("rayleigh_fraction must be positive and finite, got " + num(rayleigh_fraction));
    if (!(damping_resolution > 0.0 && damping_resolution < 2.0))
      fail("damping_resolution (largest c dt / m*) must lie in (0, 2), got " +
           num(damping_resolution));
    if (!(max_overlap_ratio > 0.0) || !std::isfinite(max_overlap_ratio))
      fail("max_overlap_ratio (largest delta_max / R*) must be positive and finite, got " +
           num(max_overlap_ratio));
    if constexpr (requires { Damping::solved_for_the_clamp; })
      if (!clamp_normal_force)
        fail(
            "clamp_normal_force = false with a damping solved for the clamped force (restitution): "
            "the restitution "
            "would not come out as asked; give the damping as gamma_n (Eq. 5) to read Eq. 5 "
            "unclamped");
    if constexpr (may_pull<Normal> && requires { damping.implicit; })
      if (damping.implicit && clamp_normal_force)
        fail(std::string("implicit damping with the normal part ") + Normal::name +
             ", which may pull, and clamp_normal_force = true: the implicit solve bounds the "
             "total normal force at zero, which would cut the part's pull; use the explicit "
             "damping (implicit = false) or clamp_normal_force = false");
  }

  template <class Archive>
  void checkpoint(Archive& a) const {
    normal.checkpoint(a);
    damping.checkpoint(a);
    tangential.checkpoint(a);
    rolling.checkpoint(a);
    twisting.checkpoint(a);
    a.param("steps_per_contact", steps_per_contact);
    a.param("rayleigh_fraction", rayleigh_fraction);
    a.param("damping_resolution", damping_resolution);
    a.param("max_overlap_ratio", max_overlap_ratio);
    a.param("clamp_normal_force", clamp_normal_force);
  }

  /// Two materials in contact as one law (grains::Materials): each part's mix; the accuracy
  /// settings are the simulation's, so they must agree (refused otherwise, naming the setting).
  static ContactModel mix(const ContactModel& a, const ContactModel& b) {
    require_same_settings(a, b);
    return {Normal::mix(a.normal, b.normal),
            Damping::mix(a.damping, b.damping),
            Tangential::mix(a.tangential, b.tangential),
            a.steps_per_contact,
            a.rayleigh_fraction,
            a.damping_resolution,
            a.max_overlap_ratio,
            a.clamp_normal_force,
            Rolling::mix(a.rolling, b.rolling),
            Twisting::mix(a.twisting, b.twisting)};
  }
  /// Refuses two materials whose accuracy settings (steps_per_contact, rayleigh_fraction,
  /// damping_resolution, max_overlap_ratio) differ, naming the first.
  template <class L>
  static void require_same_settings(const L& a, const L& b) {
    auto same = [](const char* what, double x, double y) {
      if (x != y)
        throw std::invalid_argument(
            std::string("grains::Materials: the materials differ in ") + what + " (" +
            message_number(x) + " and " + message_number(y) +
            "): it is an accuracy setting of the simulation, give every material the same");
    };
    same("steps_per_contact", a.steps_per_contact, b.steps_per_contact);
    same("rayleigh_fraction", a.rayleigh_fraction, b.rayleigh_fraction);
    same("damping_resolution", a.damping_resolution, b.damping_resolution);
    same("max_overlap_ratio", a.max_overlap_ratio, b.max_overlap_ratio);
    if (a.clamp_normal_force != b.clamp_normal_force)
      throw std::invalid_argument(
          "grains::Materials: the materials read Eq. 5 differently (clamp_normal_force): "
          "give every material the same reading");
  }

  /// The prepared parts: the kernel of the contact pass.
  struct Prepared {
    typename Normal::Prepared n{};
    typename Damping::Prepared d{};
    typename Tangential::Prepared t{};
    bool clamp = true;  ///< clamp_normal_force
    double tangential_cap =
        0.0;  ///< damping_resolution: the implicit path's cap of c dt / m* (model_lane)
    [[no_unique_address]] typename Rolling::Prepared r{};
    [[no_unique_address]] typename Twisting::Prepared w{};
    /// The contact passes hand the angular velocities and take the couples (CoupleKernel).
    static constexpr bool applies_couples = couples;

    /// Whether the normal damping is left to the Simulation's implicit solve.
    bool implicit_damping() const {
      if constexpr (requires { d.implicit; })
        return d.implicit;
      else
        return false;
    }
    /// Whether Eq. 5 is clamped at zero force (the solve's bounds).
    bool clamps() const { return clamp; }
    /// For that solve: the elastic normal force F_el [N] and the damping coefficient c [kg/s] at
    /// overlap d [m], R* [m], m* [kg] (one law: the material pair is not read). With clamps()
    /// and implicit_damping() this makes the kernel a StiffDampingKernel, so that a scene with
    /// grains::ImplicitDamping solves its damping and one without refuses it at initialize().
    std::array<double, 2> elastic_and_damping(double overlap, double r, double m,
                                              std::uint32_t = 0) const {
      const contact::Elastic<double> el = n.template elastic<double>(overlap, r);
      return {el.force, d.template coefficient<double>(el.stiffness, [m] { return m; })};
    }

    static constexpr std::size_t history_fields = sizeof(History) / sizeof(double);

    void force_lanes(const ContactLanes& c, double dt) const {
      with_parts([&]<bool Clamp, bool Implicit>(const auto& t_part) {
        contact::by_registers<history_fields>(c, [&](const ContactLanes& l, std::size_t k) {
          contact::model_lane<simd::Double, Clamp, Implicit, may_pull<Normal>>(
              n, d, t_part, r, w, l, k, dt, tangential_cap);
        });
      });
    }

    /// One contact alone: the lane kernel (its padded register, so that a contact alone gets the
    /// bits it gets in a block: contact/lane_registers.hpp). ContactPoint carries no rotation: a
    /// law with couples sees the bodies' angular velocities w_i, w_j [rad/s] here and writes the
    /// couple on body i [N m] to *couple (the contact passes use force_lanes, which has both).
    ContactForce force(const ContactPoint& p, History& h, double dt,
                       const Eigen::Vector3d& w_i = Eigen::Vector3d::Zero(),
                       const Eigen::Vector3d& w_j = Eigen::Vector3d::Zero(),
                       Eigen::Vector3d* couple = nullptr) const {
      const double nx = p.normal.x(), ny = p.normal.y(), nz = p.normal.z();
      const double vx = p.relative_velocity.x(), vy = p.relative_velocity.y(),
                   vz = p.relative_velocity.z();
      ContactForce out;
      double fx, fy, fz;
      auto columns = std::bit_cast<std::array<double, sizeof(History) / sizeof(double)>>(h);
      ContactLanes one{1,
                       &nx,
                       &ny,
                       &nz,
                       &p.overlap,
                       &p.effective_radius,
                       &p.effective_mass,
                       &vx,
                       &vy,
                       &vz,
                       &fx,
                       &fy,
                       &fz,
                       &out.elastic_energy,
                       &out.damping_dissipated,
                       &out.friction_dissipated,
                       columns.data(),
                       1};
      double mx = 0.0, my = 0.0, mz = 0.0;
      if constexpr (couples) {
        one.wix = &w_i.x(), one.wiy = &w_i.y(), one.wiz = &w_i.z();
        one.wjx = &w_j.x(), one.wjy = &w_j.y(), one.wjz = &w_j.z();
        one.mx = &mx, one.my = &my, one.mz = &mz;
      }
      force_lanes(one, dt);
      h = std::bit_cast<History>(columns);
      if (couple) *couple = Eigen::Vector3d(mx, my, mz);
      out.force = Eigen::Vector3d(fx, fy, fz);
      return out;
    }

   private:
    /// f<clamp>(t), or f<clamp>(Frictionless) when the tangential part is inactive (no friction:
    /// its code is not run at all).
    template <class F>
    [[gnu::always_inline]] inline void with_parts(F&& f) const {
      auto with_clamp = [&](const auto& t_part) {
        if (implicit_damping()) {
          if (clamp)
            f.template operator()<true, true>(t_part);
          else
            f.template operator()<false, true>(t_part);
        } else if (clamp) {
          f.template operator()<true, false>(t_part);
        } else {
          f.template operator()<false, false>(t_part);
        }
      };
      if constexpr (!std::is_same_v<Tangential, contact::Frictionless>) {
        if (t.active()) return with_clamp(t);
      }
      with_clamp(contact::Frictionless::Prepared{});
    }
  };

  Prepared prepared() const {
    validate();
    Prepared k;
    k.n = normal.prepared();
    k.d = damping.prepared(normal);
    k.t = tangential.prepared(normal, k.d);
    k.clamp = clamp_normal_force;
    k.tangential_cap = damping_resolution;
    k.r = rolling.prepared(normal, k.d, tangential);
    k.w = twisting.prepared(normal, k.d, tangential);
    return k;
  }

  /// Convenience for single evaluations; the simulation caches prepared() instead.
  ContactForce force(const ContactPoint& p, History& h, double dt,
                     const Eigen::Vector3d& w_i = Eigen::Vector3d::Zero(),
                     const Eigen::Vector3d& w_j = Eigen::Vector3d::Zero(),
                     Eigen::Vector3d* couple = nullptr) const {
    return prepared().force(p, h, dt, w_i, w_j, couple);
  }

  /// Refuses an impact the normal law cannot model: its elastic maximum overlap at the scale's
  /// impact speed, for the heaviest body on the smallest sphere (pair: m* = m / 2, R* = r / 2;
  /// wall: m, r), against max_overlap_ratio R*. No time step cures it.
  void check_impact(const ContactScale& s) const {
    if (!(s.max_speed > 0.0)) return;
    for (int wall = 0; wall < 2; ++wall) {
      if (!(wall ? s.walls : s.sphere_pairs)) continue;
      const double m = wall ? s.max_mass : 0.5 * s.max_mass,
                   r = wall ? s.min_radius : 0.5 * s.min_radius;
      const double dm = normal.max_overlap(m, r, s.max_speed);
      if (!(dm <= max_overlap_ratio * r))
        throw ImpactBeyondModel(
            "impact beyond the " + std::string(Normal::name) + " small-strain model: at " +
            num(s.max_speed) + " m/s the predicted " + (wall ? "sphere-wall" : "sphere-sphere") +
            " overlap is delta_max = " + num(dm) + " m = " + num(dm / r) + " R* (R* = " + num(r) +
            " m, m* = " + num(m) + " kg), above max_overlap_ratio = " + num(max_overlap_ratio) +
            "; lower the impact speed, or raise max_overlap_ratio "
            "to accept it knowingly");
    }
  }

  /// The step the law tolerates (the terms in the header); pairs of the lightest bodies with the
  /// largest spheres, and walls, are both checked.
  TimeStepLimit time_step_limit(const ContactScale& s) const {
    validate();
    TimeStepLimit best;
    if constexpr (requires { normal.rayleigh_time(s.min_radius, s.min_density); }) {
      const double t_r = s.rayleigh ? normal.rayleigh_time(s.min_radius, s.min_density) : 0.0;
      if (s.rayleigh)
        best = tighter(best, {"Rayleigh time x " + num(rayleigh_fraction), rayleigh_fraction * t_r,
                              "t_R = " + num(t_r) + " s for R = " + num(s.min_radius) +
                                  " m, rho = " + num(s.min_density) + " kg/m^3"});
    }
    if (s.max_speed > 0.0) {
      const auto d = damping.prepared(normal);
      for (int wall = 0; wall < 2; ++wall) {
        if (!(wall ? s.walls : s.sphere_pairs)) continue;
        const double m = wall ? s.min_mass : 0.5 * s.min_mass;
        const double r = wall ? s.max_radius : 0.5 * s.max_radius;
        const char* what = wall ? "sphere-wall" : "sphere-sphere";
        const double t_c = normal.contact_duration(m, r, s.max_speed);
        best = tighter(
            best, {std::string(Normal::name) + " contact duration / " + num(steps_per_contact),
                   t_c / steps_per_contact,
                   std::string(what) + " t_c = " + num(t_c) + " s at impact speed " +
                       num(s.max_speed) + " m/s, m* = " + num(m) + " kg, R* = " + num(r) + " m"});
        const double dm = normal.max_overlap(m, r, s.max_speed);
        const double c =
            d.template coefficient<double>(normal.stiffness_at(dm, r), [m] { return m; });
        bool implicit = false;
        if constexpr (requires { damping.implicit; }) implicit = damping.implicit;
        if (c > 0.0 && !implicit)
          best = tighter(best, {"damping limit " + num(damping_resolution) +
                                    " m*/c (explicit stability needs < 2 m*/c)",
                                damping_resolution * m / c,
                                std::string(what) + " c = " + num(c) + " kg/s at overlap " +
                                    num(dm) + " m, m* = " + num(m) + " kg" + damping.detail()});
        if constexpr (couples) {
          const contact::CoupleScale cs{m,
                                        r,
                                        dm,
                                        normal.stiffness_at(dm, r),
                                        implicit ? 0.0 : c,
                                        steps_per_contact,
                                        damping_resolution,
                                        what};
          best = tighter(best, rolling.time_step_limit(cs));
          best = tighter(best, twisting.time_step_limit(cs));
        }
      }
    }
    return best;
  }

 private:
  static std::string num(double v) { return message_number(v); }
};

}  // namespace grains
