#pragma once
// grains::HertzMindlin: Hertz normal force with viscoelastic damping and the Mindlin-Deresiewicz
// tangential force, between two primary spheres of different bodies or a sphere and a plane wall
// of the same material.
//
// Normal (Ferraz, Eq. 5; Hertz 1882):
//   F_n = max(0, 4/3 E* sqrt(R*) d^{3/2} + c(d) v_n) n,   E* = Y / (2 (1 - nu^2)),
//   R* = R_i R_j / (R_i + R_j) (R_i for a wall), d the overlap, v_n = -(v_i - v_j) . n > 0
//   approaching. (4/3 E* sqrt(R*) is the paper's 2/3 E sqrt(R) with E = Y/(1 - nu^2).) Damping, one
//   of:
//   - gamma_n [s] (Eq. 5; Brilliantov et al., Phys. Rev. E 53, 5382 (1996),
//   doi:10.1103/PhysRevE.53.5382):
//       c = gamma_n E sqrt(R* d) = 2 gamma_n E* sqrt(R* d); restitution falls with impact speed.
//   - restitution e in (0, 1] (Tsuji, Tanaka, Ishida, Powder Technol. 71, 239 (1992),
//       doi:10.1016/0032-5910(92)88030-L): c = alpha(e) sqrt(m* k_n), k_n = 2 E* sqrt(R* d); the
//       restitution is then independent of the impact speed and alpha(e) is solved numerically
//       (grains/contact/tsuji_restitution.hpp) so that the restitution that comes out is e.
//   The clamp at zero removes the tensile force the damping term would give at the end of a
//   contact (cohesion belongs to the long-range policy), in both damping modes; with gamma_n,
//   clamp_normal_force = false reads Eq. 5 as printed (no clamp; |F_n| in Eq. 7).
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
// Evaluation: HertzMindlin is the composition ContactModel<Hertz, Viscous or Restitution,
// MindlinDeresiewicz> (grains/contact/contact_model.hpp and contact/parts/), the damping part
// chosen by which of gamma_n and restitution is given: one branch-free kernel (both regimes
// computed, the regime selects), run by the simulation over blocks of contacts in SIMD lanes
// (Prepared::force_lanes) and by force() on one lane, so a single contact and a block get the
// same physics code.
#include <Eigen/Core>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <grains/concepts/contact_law.hpp>
#include <grains/contact/contact_model.hpp>
#include <grains/contact/parts/hertz.hpp>
#include <grains/contact/parts/mindlin_deresiewicz.hpp>
#include <grains/contact/parts/restitution.hpp>
#include <grains/contact/parts/viscous.hpp>
#include <grains/core/time_step_limit.hpp>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

namespace grains {

struct HertzMindlin {
  double young_modulus = 0.0;           ///< Y [Pa], > 0
  double poisson_ratio = 0.0;           ///< nu, in (-1, 0.5)
  double friction = 0.0;                ///< mu (gamma_t of Eq. 7), >= 0
  std::optional<double> gamma_n{};      ///< normal damping time of Eq. 5 [s], >= 0; or give:
  std::optional<double> restitution{};  ///< e in (0, 1], speed independent (Tsuji damping)
  double steps_per_contact = 30.0;   ///< a step may not exceed the fastest contact duration / this
  double rayleigh_fraction = 0.5;    ///< a step may not exceed this fraction of the Rayleigh time
  double damping_resolution = 0.07;  ///< largest c dt / m* allowed (explicit stability: < 2)
  /// Largest predicted Hertz overlap delta_max / R* accepted at the checked impact speed (Hertz is
  /// a small-strain law: 0.1 by default; raise it to accept harder impacts knowingly).
  double max_overlap_ratio = 0.1;
  /// Eq. 5 clamped at F_n >= 0 (true, the default: a contact pushes, never pulls) or as printed
  /// (false: the damping may pull at the end of a contact; gamma_n only; docs/contacts.md).
  bool clamp_normal_force = true;
  /// gamma_n's damping integrated implicitly (a backward-Euler impulse over the contact network
  /// each step, by the Simulation; docs/contacts.md "Stiff damping"): stable for any gamma_n at the
  /// step the elastic limits allow, the paper's 5e-4 s included. Default: explicit.
  bool stiff_damping = false;
  /// With stiff_damping, clamped: Eq. 7's Coulomb limit from the elastic normal force alone
  /// instead of the paper's F_el + F_d with the last step's damping force (the default).
  /// Unclamped the limit is F_el alone in any case (contact::Viscous::elastic_friction_limit).
  bool stiff_friction_elastic = false;

  /// Per-contact memory: tangential displacement and what the energy terms need of the last step.
  using History = contact::ContactHistory;

  /// The two compositions HertzMindlin is, by damping mode.
  using Eq5Model = ContactModel<contact::Hertz, contact::Viscous, contact::MindlinDeresiewicz>;
  using RestitutionModel =
      ContactModel<contact::Hertz, contact::Restitution, contact::MindlinDeresiewicz>;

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
    a.param("clamp_normal_force", clamp_normal_force);
    a.param("stiff_damping", stiff_damping);
    a.param("stiff_friction_elastic", stiff_friction_elastic);
  }

  /// The Hertz part of this material.
  contact::Hertz hertz() const { return {young_modulus, poisson_ratio}; }
  /// The composition of the given damping mode, with this law's parameters.
  Eq5Model eq5_model() const {
    return {hertz(),           {gamma_n.value_or(0.0), stiff_damping, stiff_friction_elastic},
            {friction},        steps_per_contact,
            rayleigh_fraction, damping_resolution,
            max_overlap_ratio, clamp_normal_force};
  }
  RestitutionModel restitution_model() const {
    return {hertz(),           {restitution.value_or(1.0)}, {friction},        steps_per_contact,
            rayleigh_fraction, damping_resolution,          max_overlap_ratio, clamp_normal_force};
  }

  /// f(the composition of the law's damping mode).
  template <class F>
  decltype(auto) with_model(F&& f) const {
    return gamma_n ? f(eq5_model()) : f(restitution_model());
  }

  /// Two materials in contact as one law (grains::Materials; docs/contacts.md "Materials"): the
  /// mix of the composition (ContactModel::mix: the equivalent Y and nu of the pair's E* and G*,
  /// the mean friction, the mean gamma_n or restitution). Both must give their damping the same
  /// way, with the same accuracy settings (refused otherwise, named).
  static HertzMindlin mix(const HertzMindlin& a, const HertzMindlin& b) {
    if (a.gamma_n.has_value() != b.gamma_n.has_value() ||
        a.restitution.has_value() != b.restitution.has_value())
      throw std::invalid_argument(
          "grains::Materials: one material gives its damping as gamma_n and another as "
          "restitution; give every HertzMindlin material the same kind of damping");
    HertzMindlin m = a;
    auto take = [&m](const auto& model) {
      m.young_modulus = model.normal.young_modulus;
      m.poisson_ratio = model.normal.poisson_ratio;
      m.friction = model.tangential.friction;
      return model.damping;
    };
    if (a.gamma_n)
      m.gamma_n = take(Eq5Model::mix(a.eq5_model(), b.eq5_model())).gamma_n;
    else
      m.restitution =
          take(RestitutionModel::mix(a.restitution_model(), b.restitution_model())).restitution;
    return m;
  }

  /// Refused with the parameter named: not exactly one of gamma_n and restitution, or a bad
  /// parameter of a part (contact::Hertz, Viscous, Restitution, MindlinDeresiewicz) or of the
  /// model (steps_per_contact, rayleigh_fraction, damping_resolution, max_overlap_ratio).
  void validate() const {
    if (gamma_n.has_value() == restitution.has_value())
      throw std::invalid_argument(
          "grains::HertzMindlin: give the normal damping either as gamma_n [s] (Eq. 5) or "
          "as restitution e in (0, 1] (restitution = 1 for elastic contacts), not both and "
          "not neither");
    if (stiff_damping && !gamma_n)
      throw std::invalid_argument(
          "grains::HertzMindlin: stiff_damping integrates Eq. 5's gamma_n implicitly; give "
          "gamma_n (restitution damping is explicit and needs no stiff treatment)");
    if (stiff_friction_elastic && !stiff_damping)
      throw std::invalid_argument(
          "grains::HertzMindlin: stiff_friction_elastic chooses the Coulomb limit of "
          "stiff_damping; set stiff_damping too");
    with_model([](const auto& m) { m.validate(); });
  }

  /// Refuses an impact this law cannot model (ContactModel::check_impact: Hertz's small-strain
  /// limit max_overlap_ratio).
  void check_impact(const ContactScale& s) const {
    with_model([&](const auto& m) { m.check_impact(s); });
  }

  /// E* = Y / (2 (1 - nu^2)) [Pa] of two bodies (or a body and a wall) of this material.
  double effective_modulus() const { return hertz().effective_modulus(); }
  /// G = Y / (2 (1 + nu)) [Pa].
  double shear_modulus() const { return hertz().shear_modulus(); }
  /// Tsuji coefficient alpha (0 in the gamma_n mode).
  double tsuji_alpha() const {
    return restitution ? hertz().restitution_factor(*restitution) : 0.0;
  }

  /// The law's kernel for the contact pass: the prepared composition of its damping mode.
  struct Prepared {
    Eq5Model::Prepared eq5{};
    RestitutionModel::Prepared tsuji{};
    bool use_eq5 = false;
    void force_lanes(const ContactLanes& c, double dt) const {
      if (use_eq5)
        eq5.force_lanes(c, dt);
      else
        tsuji.force_lanes(c, dt);
    }
    ContactForce force(const ContactPoint& p, History& h, double dt) const {
      return use_eq5 ? eq5.force(p, h, dt) : tsuji.force(p, h, dt);
    }
    bool implicit_damping() const { return use_eq5 && eq5.implicit_damping(); }
    bool clamps() const { return use_eq5 ? eq5.clamp : tsuji.clamp; }
    std::array<double, 2> elastic_and_damping(double overlap, double r, double m,
                                              std::uint32_t = 0) const {
      return use_eq5 ? eq5.elastic_and_damping(overlap, r, m)
                     : tsuji.elastic_and_damping(overlap, r, m);
    }
  };

  Prepared prepared() const {
    validate();
    Prepared k;
    k.use_eq5 = gamma_n.has_value();
    if (k.use_eq5)
      k.eq5 = eq5_model().prepared();
    else
      k.tsuji = restitution_model().prepared();
    return k;
  }

  /// Convenience for single evaluations; the simulation caches prepared() instead.
  ContactForce force(const ContactPoint& p, History& h, double dt) const {
    return prepared().force(p, h, dt);
  }

  /// Hertz contact duration of an elastic impact, 2.868 (m*^2 / (R* E*^2 v))^{1/5} [s].
  double contact_duration(double effective_mass, double effective_radius, double speed) const {
    return hertz().contact_duration(effective_mass, effective_radius, speed);
  }
  /// Largest overlap of an elastic impact, (15 m* v^2 / (16 E* sqrt(R*)))^{2/5} [m].
  double elastic_max_overlap(double effective_mass, double effective_radius, double speed) const {
    return hertz().max_overlap(effective_mass, effective_radius, speed);
  }
  /// Rayleigh time pi R sqrt(rho / G) / (0.1631 nu + 0.8766) [s] (Thornton; see docs/contacts.md).
  double rayleigh_time(double radius, double density) const {
    return hertz().rayleigh_time(radius, density);
  }

  /// The step the law tolerates (ContactModel::time_step_limit): the tightest of the contact
  /// duration at the fastest impact (/ steps_per_contact), the Rayleigh time (x
  /// rayleigh_fraction) and the damping limit damping_resolution m* / c, c taken at the elastic
  /// maximum overlap (an upper bound of the damped one). An explicit step is unstable beyond
  /// 2 m*/c; the default 0.07 keeps the restitution within 1 % of the requested e
  /// (docs/contacts.md).
  TimeStepLimit time_step_limit(const ContactScale& s) const {
    validate();
    return with_model([&](const auto& m) { return m.time_step_limit(s); });
  }

 private:
  static std::string num(double v) { return message_number(v); }
};

static_assert(ContactLaw<HertzMindlin>);

}  // namespace grains
