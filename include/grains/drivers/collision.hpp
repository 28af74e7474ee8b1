#pragma once
// grains::contact::simulate_collision: one binary collision of two primary spheres run through
// grains::Simulation with a given contact law, measured the way experiments and the DEM
// literature define it. Used by the `collision` tool and the contact tests.
//
// Set-up: centre-of-mass frame, relative approach speed v along +x, the line of centres at impact
// tilted by `angle` from the approach direction (0 = head-on); no gravity, no walls.
// Measured: contact duration (gap crossings interpolated linearly between steps), normal
// restitution e_n = -v'_n / v_n of the centre velocities along the bisector of the normals at the
// start and the end of the contact, tangential restitution e_t = -u'_t / u_t of the contact-point
// tangential velocity (u_t = 0 for head-on impacts: reported as NaN), largest overlap, and the
// energy balance.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <grains/concepts/contact_law.hpp>
#include <grains/contact/implicit_damping.hpp>
#include <grains/core/time_step_limit.hpp>
#include <grains/particle/primary_sphere.hpp>
#include <grains/passes/contact_passes.hpp>
#include <grains/simulation.hpp>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

namespace grains::contact {

/// A homogeneous sphere as a particle type (isotropic: no rotation policy needed).
struct CollisionSphere {
  static constexpr std::size_t sphere_count = 1;
  static constexpr bool isotropic = true;
  double radius = 0.0;   ///< [m]
  double density = 0.0;  ///< [kg/m^3]
  double volume() const { return 4.0 / 3.0 * M_PI * radius * radius * radius; }
  double mass() const { return density * volume(); }
  Eigen::Vector3d principal_moments() const {
    return Eigen::Vector3d::Constant(0.4 * mass() * radius * radius);
  }
  std::array<PrimarySphere, 1> body_spheres() const { return {PrimarySphere{{0, 0, 0}, radius}}; }
  double bounding_radius() const { return radius; }
};

struct CollisionSetup {
  double radius1 = 0.0;  ///< [m]
  double radius2 = 0.0;  ///< [m]
  double density = 0.0;  ///< [kg/m^3]
  double speed = 0.0;    ///< relative approach speed [m/s]
  double angle = 0.0;    ///< impact angle between approach direction and line of centres [rad]
  std::optional<double> dt{};   ///< time step [s]; default: the largest step the policies tolerate
  std::uint32_t material1 = 0;  ///< sphere 1's material (a grains::Materials law only)
  std::uint32_t material2 = 0;  ///< sphere 2's material
  /// Run to this time [s] instead of stopping once the spheres separate (an over-damped contact
  /// creeps apart for ever).
  std::optional<double> end_time{};
  /// Called every trace_every steps (and at the last) with (t [s], overlap [m], approach speed
  /// over the last step from the positions [m/s], normal force [N]); empty: no trace.
  std::function<void(double, double, double, double)> trace{};
  std::size_t trace_every = 100;
};

struct CollisionResult {
  double dt = 0.0;                ///< step used [s]
  bool dt_chosen = false;         ///< true when the step was picked from the limits
  TimeStepLimit limit;            ///< tightest limit of the set-up
  double contact_duration = 0.0;  ///< [s]
  double restitution_normal = 0.0;
  double restitution_tangential = std::numeric_limits<double>::quiet_NaN();
  double max_overlap = 0.0;          ///< [m]
  double kinetic_before = 0.0;       ///< [J]
  double kinetic_after = 0.0;        ///< [J]
  double dissipated_damping = 0.0;   ///< [J]
  double dissipated_friction = 0.0;  ///< [J]
  double energy_error = 0.0;         ///< (E_total(end) - E_total(0)) / kinetic_before
  double hertz_duration = 0.0;  ///< 2.868 (m*^2 / (R* E*^2 v))^{1/5} when the law offers it [s]
  bool separated = false;       ///< false: still touching when the run was stopped
  std::size_t steps = 0;
};

inline void validate(const CollisionSetup& s) {
  auto positive = [](double v, const char* what) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw std::invalid_argument(std::string("grains::contact::simulate_collision: ") + what +
                                  " must be positive and finite, got " + message_number(v));
  };
  positive(s.radius1, "radius1 [m]");
  positive(s.radius2, "radius2 [m]");
  positive(s.density, "density [kg/m^3]");
  positive(s.speed, "speed [m/s]");
  if (!(s.angle >= 0.0 && s.angle < 0.5 * M_PI))
    throw std::invalid_argument(
        "grains::contact::simulate_collision: angle must lie in [0, 90) "
        "degrees, got " +
        message_number(s.angle * 180.0 / M_PI));
  if (s.dt) positive(*s.dt, "dt [s]");
  if (s.end_time) positive(*s.end_time, "end_time [s]");
  if (s.trace_every < 1)
    throw std::invalid_argument(
        "grains::contact::simulate_collision: trace_every must be at least 1 step");
}

/// Refuses a result that is not a number (the state stayed finite, or the Simulation would have
/// stopped): a measure of the geometry failed, e.g. the normals at the start and the end of the
/// contact opposite (the centres passed each other: their bisector has no direction). Thrown as
/// ImpactBeyondModel, with the largest overlap reached. The tangential restitution is checked
/// when the impact is oblique (`oblique`: head-on it is NaN by definition, reported as none).
inline void require_finite(const CollisionResult& r, const CollisionSetup& s, bool oblique) {
  const std::pair<const char*, double> measured[] = {
      {"contact duration", r.contact_duration},
      {"normal restitution", r.restitution_normal},
      {"largest overlap", r.max_overlap},
      {"kinetic energy after", r.kinetic_after},
      {"damping dissipation", r.dissipated_damping},
      {"friction dissipation", r.dissipated_friction},
      {"energy balance", r.energy_error}};
  const double rstar = s.radius1 * s.radius2 / (s.radius1 + s.radius2);
  for (const auto& [what, v] : measured)
    if (!std::isfinite(v))
      throw ImpactBeyondModel(
          "grains::contact::simulate_collision: the " + std::string(what) + " came out " +
          message_number(v) + " (largest overlap " + message_number(r.max_overlap) +
          " m = " + message_number(r.max_overlap / rstar) +
          " R*): the impact lies beyond what the "
          "measurement defines (spheres passing through each other have no line of centres "
          "to measure along); lower the impact speed");
  if (oblique && !std::isfinite(r.restitution_tangential))
    throw ImpactBeyondModel(
        "grains::contact::simulate_collision: the tangential restitution of an oblique impact "
        "came out " +
        message_number(r.restitution_tangential) + "; lower the impact speed");
}

/// The most steps simulate_collision takes; a longer collision is refused before its first step.
inline constexpr double max_collision_steps = 1e8;

/// Runs the collision. Throws std::invalid_argument for bad set-ups and grains::UnsafeTimeStep
/// when s.dt exceeds what the law tolerates.
template <ContactLaw Law>
CollisionResult simulate_collision(const Law& law, const CollisionSetup& s) {
  validate(s);
  law.validate();
  // The stiff damping's solve only for a law that may ask for it.
  using Sim =
      std::conditional_t<StiffDampingLaw<Law>, Simulation<CollisionSphere, Law, ImplicitDamping>,
                         Simulation<CollisionSphere, Law>>;
  Sim sim{law};
  const CollisionSphere p1{s.radius1, s.density}, p2{s.radius2, s.density};
  const double m1 = p1.mass(), m2 = p2.mass(), reach = s.radius1 + s.radius2;
  for (const auto& [m, r] : {std::pair{m1, s.radius1}, std::pair{m2, s.radius2}})
    if (!(m > 0.0) || !std::isnormal(m) || !std::isnormal(0.4 * m * r * r) || !std::isfinite(reach))
      throw std::invalid_argument(
          "grains::contact::simulate_collision: a sphere of radius " + message_number(r) +
          " m and density " + message_number(s.density) + " kg/m^3 has mass " + message_number(m) +
          " kg and moment of inertia " + message_number(0.4 * m * r * r) +
          " kg m^2, which a double cannot hold; give physical sizes and densities");
  const Eigen::Vector3d n0(std::cos(s.angle), std::sin(s.angle), 0.0);  // from 1 to 2 at impact
  const double gap = 0.02 * reach;
  // Sphere 2 sits where the approach along x brings it to touch sphere 1 with normal n0.
  const Eigen::Vector3d x2 = reach * n0 + Eigen::Vector3d(gap, 0, 0);
  const Eigen::Vector3d vrel(-s.speed, 0, 0);  // v2 - v1
  const Eigen::Vector3d xc = m2 / (m1 + m2) * x2;
  sim.add_particle(p1, -xc, Eigen::Quaterniond::Identity(), -m2 / (m1 + m2) * vrel);
  sim.add_particle(p2, x2 - xc, Eigen::Quaterniond::Identity(), m1 / (m1 + m2) * vrel);
  if constexpr (Sim::has_materials) {
    sim.set_material(0, s.material1);
    sim.set_material(1, s.material2);
  }
  sim.set_expected_impact_speed(s.speed);

  // An overlap of R* or more lets a centre reach the other sphere (or a wall): no overlap ratio
  // beyond that models a contact (docs/contacts.md, "How deep an overlap can be modelled").
  if constexpr (requires { law.max_overlap_ratio; })
    if (!(law.max_overlap_ratio < 1.0))
      throw std::invalid_argument(
          "grains::contact::simulate_collision: max_overlap_ratio must lie in (0, 1), got " +
          message_number(law.max_overlap_ratio) +
          ": an overlap of R* or more lets a sphere's centre reach the other sphere or a "
          "wall, where no contact law holds");
  CollisionResult out;
  out.limit = sim.time_step_limit();
  // A limit below the smallest normal double is no step either (a subnormal step loses digits
  // and the collision takes more steps than a run has): refused as 0 is (require_resolvable),
  // naming the term and the values behind it, not proposing the step.
  if (!(out.limit.max_dt >= std::numeric_limits<double>::min()))
    throw std::invalid_argument(
        "grains::contact::simulate_collision: the largest safe step, set by " + out.limit.term +
        " (" + out.limit.detail + "), is " + message_number(out.limit.max_dt) +
        " s, below the smallest normal double (2.2e-308 s): no double-precision step "
        "resolves it; change the parameters that set it");
  out.dt_chosen = !s.dt.has_value();
  out.dt = s.dt ? *s.dt : out.limit.max_dt;
  if (!std::isfinite(out.dt))
    throw std::invalid_argument(
        "grains::contact::simulate_collision: the contact law gives no "
        "time-step limit; pass dt");
  sim.set_time_step(out.dt);
  sim.initialize();  // throws UnsafeTimeStep for an unsafe dt
  const double mstar = m1 * m2 / (m1 + m2), rstar = s.radius1 * s.radius2 / reach;
  if constexpr (requires { law.contact_duration(mstar, rstar, s.speed); })
    out.hertz_duration = law.contact_duration(mstar, rstar, s.speed);
  const auto e0 = sim.energy();
  out.kinetic_before = e0.kinetic();

  const auto& B = sim.bodies();
  auto centre_gap = [&] { return (B.position(1) - B.position(0)).norm() - reach; };
  auto contact_velocity =
      [&](const Eigen::Vector3d& n) {  // of 2 relative to 1 at the contact point
        const Eigen::Vector3d c1 = B.position(0) + n * s.radius1,
                              c2 = B.position(1) - n * s.radius2;
        return Eigen::Vector3d(B.velocity(1) + B.omega_world(1).cross(c2 - B.position(1)) -
                               B.velocity(0) - B.omega_world(0).cross(c1 - B.position(0)));
      };
  const Eigen::Vector3d ut_in = vrel - vrel.dot(n0) * n0;

  // Horizon: the approach, then many elastic contact times (over-damped contacts end later).
  const double t_guess = out.hertz_duration > 0.0 ? out.hertz_duration : reach / s.speed;
  const double horizon_steps = s.end_time ? std::ceil(*s.end_time / out.dt)
                                          : (gap / s.speed + 50.0 * t_guess) / out.dt + 10.0;
  if (!(horizon_steps <= max_collision_steps))
    throw std::invalid_argument(
        "the collision would take up to " + message_number(horizon_steps) +
        " steps at dt = " + message_number(out.dt) + " s (approach " +
        message_number(gap / s.speed) + " s, contact about " + message_number(t_guess) +
        " s), more than " + message_number(max_collision_steps) +
        (out.dt_chosen ? "; the largest safe step is set by " + out.limit.term +
                             ": change the inputs that set it (a weaker damping, a softer "
                             "material) or the approach speed"
                       : std::string("; give a larger dt")));
  const auto max_steps = static_cast<std::size_t>(horizon_steps);
  double g_prev = centre_gap(), t_start = -1.0, t_end = -1.0;
  auto trace = [&](double g) {
    double fn = 0.0;
    sim.for_each_contact([&](const ContactView& c) { fn += c.normal_force(); });
    s.trace(sim.time(), std::max(-g, 0.0), (g_prev - g) / out.dt, fn);
  };
  for (std::size_t n = 0; n < max_steps; ++n) {
    sim.step();
    ++out.steps;
    const double g = centre_gap();
    out.max_overlap = std::max(out.max_overlap, -g);
    if (s.trace && (out.steps % s.trace_every == 0 || n + 1 == max_steps)) trace(g);
    if (t_start < 0.0 && g < 0.0) t_start = sim.time() - out.dt * g / (g - g_prev);
    if (t_start >= 0.0 && g >= 0.0 && g_prev < 0.0) {
      t_end = sim.time() - out.dt * g / (g - g_prev);
      if (!s.end_time) {
        sim.step();  // one more step so that the last contact force has been applied
        ++out.steps;
        break;
      }
    }
    g_prev = g;
  }
  out.separated = t_end >= 0.0;
  out.contact_duration = out.separated ? t_end - t_start : sim.time() - std::max(t_start, 0.0);
  const Eigen::Vector3d n1 = (B.position(1) - B.position(0)).normalized();
  const Eigen::Vector3d v_out = B.velocity(1) - B.velocity(0);
  // The line of centres turns during an oblique contact; along the bisector of the normals at
  // the start and the end, the tangential velocity leaks into the normal one only at second order.
  const Eigen::Vector3d nm = (n0 + n1).normalized();
  out.restitution_normal = -v_out.dot(nm) / vrel.dot(nm);
  if (ut_in.norm() > 0.0) {
    const Eigen::Vector3d u = contact_velocity(n1);
    const Eigen::Vector3d ut = u - u.dot(n1) * n1;
    out.restitution_tangential = -ut.dot(ut_in.normalized()) / ut_in.norm();
  }
  const auto e1 = sim.energy();
  out.kinetic_after = e1.kinetic();
  out.dissipated_damping = e1.dissipated_damping;
  out.dissipated_friction = e1.dissipated_friction;
  out.energy_error = (e1.total() - e0.total()) / out.kinetic_before;
  require_finite(out, s, ut_in.norm() > 0.0);
  return out;
}

}  // namespace grains::contact
