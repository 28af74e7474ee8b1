#pragma once
// grains::detail::TimeStepGuard: the time step a scene tolerates, from the extremes of its
// particles (SceneExtent) and its policies, read by const&: the tightest limit of every policy
// (TimeStepLimit), the contact law's own limits on impacts, and the tunnelling limit (a body moves
// at most tunnelling_fraction x the smallest sphere radius per step). Simulation asks it at
// initialize(), at a contact's first impact faster than the step was checked for, and every
// check_interval steps (the rotation limit); a refusal is UnsafeTimeStep naming the term, its
// value and a safe step.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/concepts/boundary.hpp>
#include <grains/concepts/checkpointable.hpp>
#include <grains/concepts/contact_law.hpp>
#include <grains/concepts/field.hpp>
#include <grains/concepts/long_range_potential.hpp>
#include <grains/concepts/neighbor_search.hpp>
#include <grains/concepts/particle_shape.hpp>
#include <grains/concepts/rotation_integrator.hpp>
#include <grains/core/time_step_limit.hpp>
#include <grains/passes/rotation_pass.hpp>
#include <grains/passes/translation.hpp>
#include <grains/state/body_arrays.hpp>
#include <limits>
#include <span>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

namespace grains::detail {

/// A body may move at most this fraction of the smallest sphere radius per step, so that no
/// contact is stepped over (tunnelling) and none starts deeper than that.
inline constexpr double tunnelling_fraction = 0.1;

/// The impact-speed check at contact onset tolerates impacts this much faster than the step was
/// checked for (a 10 % faster impact shortens the Hertz contact by 2 %).
inline constexpr double speed_tolerance = 1.1;

/// The limit a speed [m/s] sets on the step by tunnelling, `where` saying whose speed it is.
/// Cold (as the other message builders): set-up and error paths, compiled for size.
[[gnu::cold]] inline TimeStepLimit tunnelling_limit(double speed, double min_radius,
                                                    const std::string& where) {
  std::ostringstream d;
  d.precision(4);
  d << where << " " << speed << " m/s, smallest sphere radius " << min_radius << " m";
  std::ostringstream t;
  t << "distance per step <= " << tunnelling_fraction
    << " x the smallest sphere radius (no tunnelling)";
  return {t.str(), tunnelling_fraction * min_radius / speed, d.str()};
}

/// The extremes of the scene's particles that set its time-step limits, updated by add_particle.
struct SceneExtent {
  double min_radius = std::numeric_limits<double>::infinity();   ///< smallest sphere radius [m]
  double max_radius = 0.0;                                       ///< largest sphere radius [m]
  double min_mass = std::numeric_limits<double>::infinity();     ///< lightest body [kg]
  double max_mass = 0.0;                                         ///< heaviest body [kg]
  double min_density = std::numeric_limits<double>::infinity();  ///< lowest body density [kg/m^3]
  double max_reach = 0.0;  ///< farthest sphere surface from its body's centre of mass [m]

  void add_sphere(double radius) {
    min_radius = std::min(min_radius, radius);
    max_radius = std::max(max_radius, radius);
  }
  /// A body of `mass` [kg], `volume` [m^3] and `reach` [m].
  void add_body(double mass, double volume, double reach) {
    min_density = std::min(min_density, mass / volume);
    min_mass = std::min(min_mass, mass);
    max_mass = std::max(max_mass, mass);
    max_reach = std::max(max_reach, reach);
  }
  ContactScale contact_scale(double speed) const {
    return ContactScale{min_radius, max_radius, min_mass, min_density, speed, max_mass};
  }
  /// Six fields named "extent", in the order of the members (docs/checkpoint.md).
  template <class Archive>
  void checkpoint(Archive& a) {
    for (double* v : {&min_radius, &max_radius, &min_mass, &max_mass, &min_density, &max_reach})
      a.state("extent", *v);
  }
};

/// The limits of one scene now: its policies (Roles: PolicyRoles), rotation scheme, extent,
/// bodies, spheres and the bodies' materials, all by reference, none changed.
template <class Roles, class Rotation>
struct TimeStepGuard {
  using Law = typename Roles::contact_law_type;
  const typename Roles::Tuple& policies;
  const Rotation& rotation;
  const SceneExtent& extent;
  const BodyArrays& bodies;
  const SphereArrays& spheres;
  std::span<const std::uint32_t> materials;  ///< [stored body] (a law of several materials)

  const Law& law() const { return Roles::template get<Law>(policies); }

  /// The default expected impact speed [m/s] (Simulation::set_expected_impact_speed).
  double estimated_impact_speed() const {
    double v = 0.0;
    for (std::size_t i = 0; i < bodies.size(); ++i)
      v = std::max(v, bodies.velocity(i).norm() + bodies.omega_world(i).norm() * extent.max_reach);
    double fall = 0.0;
    Roles::for_each_field(policies, [&]<class F>(const F& f) {
      if constexpr (UniformField<F>) {
        const double g = f.acceleration.norm();
        if (g > 0.0) fall = std::max(fall, std::sqrt(2.0 * g * extent_along(f.acceleration / g)));
      }
    });
    return 2.0 * v + fall;
  }

  /// The scene's extent along unit vector u [m]: a box boundary's, else the spheres'.
  double extent_along(const Eigen::Vector3d& u) const {
    if constexpr (BoxBoundary<typename Roles::boundary_type>) {
      const auto& box = Roles::template get<typename Roles::boundary_type>(policies);
      return std::abs(u.dot(box.upper - box.lower));
    }
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t s = 0; s < spheres.size(); ++s) {
      const double p = u.dot(spheres.position(s));
      lo = std::min(lo, p - spheres.radius[s]);
      hi = std::max(hi, p + spheres.radius[s]);
    }
    return hi > lo ? hi - lo : 0.0;
  }

  /// The tightest limit of every policy at impact speed `speed` [m/s].
  TimeStepLimit limit(double speed) const {
    TimeStepLimit limit;
    if constexpr (Roles::has_rotation_integrator) limit = tighter(limit, rotation_limit());
    if constexpr (Roles::has_contact_law) {
      if (bodies.size() > 0) {
        if constexpr (Roles::has_materials)
          limit = tighter(limit,
                          law().time_step_limit(extent.contact_scale(speed), materials_in_use()));
        else
          limit = tighter(limit, law().time_step_limit(extent.contact_scale(speed)));
        if (speed > 0.0) limit = tighter(limit, tunnelling(speed, "at the impact speed"));
      }
    }
    if constexpr (Roles::has_long_range) {
      const auto& potential = Roles::template get<typename Roles::long_range_type>(policies);
      if (bodies.size() > 0)
        limit = tighter(
            limit, potential.time_step_limit(extent.min_mass, double(Roles::spheres_per_body)));
    }
    require_resolvable(limit, "grains::Simulation");
    return limit;
  }
  TimeStepLimit rotation_limit() const requires Roles::has_rotation_integrator {
    return rotation.time_step_limit(rotation_batch(bodies));
  }
  TimeStepLimit tunnelling(double speed, const std::string& where) const {
    return tunnelling_limit(speed, extent.min_radius, where);
  }
  /// The limit the fastest body sets by tunnelling at step `step` (user_body(b): stored body b's
  /// add_particle() index), for the error that stops a step.
  template <class UserBody>
  [[gnu::cold]] TimeStepLimit too_fast(std::size_t step, UserBody&& user_body) const {
    const Fastest f = fastest_body(bodies);
    return tunnelling(std::sqrt(f.speed2),
                      "particle " + std::to_string(user_body(static_cast<std::uint32_t>(f.body))) +
                          " moves at step " + std::to_string(step) + " at");
  }

  /// The contact law's own limits on impacts at `speed` (e.g. Hertz's small strain), where it
  /// states them.
  void check_impact(double speed) const {
    if constexpr (ImpactCheckedLaw<Law>) {
      if (bodies.size() == 0) return;
      if constexpr (Roles::has_materials)
        law().check_impact(extent.contact_scale(speed), materials_in_use());
      else
        law().check_impact(extent.contact_scale(speed));
    }
  }
  /// Refuses dt [s] at impact speed `speed` [m/s] (ImpactBeyondModel, UnsafeTimeStep).
  void refuse_unsafe(double dt, double speed) const {
    if constexpr (Roles::has_contact_law) check_impact(speed);
    const TimeStepLimit l = limit(speed);
    if (dt > l.max_dt) throw UnsafeTimeStep(dt, l);
  }

  /// [material] Materials::body where a body has it, | Materials::wall where it is the walls'
  /// (in a scene with walls).
  std::vector<std::uint8_t> materials_in_use() const requires Roles::has_materials {
    std::vector<std::uint8_t> used(law().size(), 0);
    for (const std::uint32_t m : materials)
      if (m < used.size()) used[m] |= Law::body;
    if constexpr (Roles::has_boundary)
      if (law().wall_material < used.size()) used[law().wall_material] |= Law::wall;
    return used;
  }
};

}  // namespace grains::detail
