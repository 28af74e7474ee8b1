#pragma once
// The collision and rolling-sphere drivers (include/grains/drivers/) with the types that the
// collision and rolling_sphere tools run and the contact tests (grains_tests_contact) run too,
// compiled once for both in driver_instances.cpp (target grains_drivers): a unit that includes
// this header and links grains_drivers declares these instances (`extern template`) and
// compiles none of their code, which is most of each tool's unit (docs/building.md, "The test
// suite"). The library's headers are unchanged: a user's program instantiates the drivers as
// before.
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/contact/parts/rolling_constant_torque.hpp>
#include <grains/contact/parts/rolling_spring_dashpot.hpp>
#include <grains/drivers/collision.hpp>
#include <grains/drivers/rolling_sphere.hpp>

// driver_instances.cpp defines it as `template` (the explicit instantiation definitions).
#ifndef GRAINS_DRIVER_INSTANCE
#define GRAINS_DRIVER_INSTANCE extern template
#endif

namespace grains::contact {

// The collision tool's law.
GRAINS_DRIVER_INSTANCE CollisionResult simulate_collision<HertzMindlin>(const HertzMindlin&,
                                                                        const CollisionSetup&);

// The rolling_sphere tool's three scenes (simulate_rolling_sphere(const RollingSetup&)), each
// with rolling_sphere_law's law.
template <class R>
using RollingSphereLaw =
    decltype(rolling_sphere_law(std::declval<const RollingSetup&>(), std::declval<const R&>()));
#define GRAINS_ROLLING_INSTANCE(R)                                                                \
  GRAINS_DRIVER_INSTANCE RollingResult simulate_rolling_sphere<R>(const RollingSetup&, const R&); \
  GRAINS_DRIVER_INSTANCE RollingResult simulate_rolling_sphere_with<RollingSphereLaw<R>>(         \
      const RollingSetup&, const RollingSphereLaw<R>&)
GRAINS_ROLLING_INSTANCE(NoRolling);
GRAINS_ROLLING_INSTANCE(RollingConstantTorque);
GRAINS_ROLLING_INSTANCE(RollingSpringDashpot);
#undef GRAINS_ROLLING_INSTANCE

}  // namespace grains::contact
