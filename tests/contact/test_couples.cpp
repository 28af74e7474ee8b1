// Contact couples (ContactModel's rolling and twisting slots): the lane kernel against one
// contact at a time, the rolling parts against Ai et al.'s rolling distance and incline, the
// twisting part against its spin-down time, energy balances, threads, checkpoints, and a pour
// brought to rest.
#include <cmath>
#include <filesystem>
#include <grains/contact/parts/rolling_constant_torque.hpp>
#include <grains/contact/parts/rolling_spring_dashpot.hpp>
#include <grains/contact/parts/twisting_spring_dashpot.hpp>
#include <grains/drivers/rolling_sphere.hpp>
#include <grains/engine/scene_checkpoint.hpp>
#include <random>
#include <type_traits>
#include <vector>

#include "contact/pour.hpp"
#include "contact/rolling_checks.hpp"
#include "grains_test.hpp"
#include "step/fingerprint.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_couples {

using namespace grains;
using namespace grains::contact;

using Plain = ContactModel<Hooke, Viscous, CoulombSpring>;
using Rolls =
    ContactModel<Hooke, Viscous, CoulombSpring, RollingSpringDashpot, TwistingSpringDashpot>;
// Without couple parts the law is what it was: the same history, no couple lanes.
static_assert(std::is_same_v<Plain::History, ContactHistory>);
static_assert(!Plain::couples && !CoupleKernel<Plain::Prepared>);
static_assert(Rolls::couples && CoupleKernel<Rolls::Prepared>);
static_assert(std::is_same_v<Rolls::History, CoupleHistory>);

TEST_CASE("couples: the lane kernel gives every contact what force() gives it alone",
          "[contact][couples]") {
  // To rounding (as test_contact_lanes.cpp: the SIMD and the scalar code contract to FMAs in
  // different places); the step runs the lane kernel alone, so its bits do not depend on this.
  using grains_test::close;
  Rolls law{{1e3}, {1e-5}, {0.5}};
  law.rolling = {.rolling_friction = 0.1, .damping_ratio = 0.3};
  law.twisting = {.damping_ratio = 0.2};
  const auto k = law.prepared();
  constexpr std::size_t n = 13, fields = sizeof(CoupleHistory) / sizeof(double);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> nx(n), ny(n), nz(n), ov(n), reff(n), meff(n), vx(n), vy(n), vz(n);
  std::vector<double> wix(n), wiy(n), wiz(n), wjx(n), wjy(n), wjz(n);
  std::vector<double> fx(n), fy(n), fz(n), el(n), dd(n), fd(n), mx(n), my(n), mz(n);
  std::vector<double> columns(fields * n);
  std::vector<CoupleHistory> alone(n);
  for (std::size_t q = 0; q < n; ++q) {
    Eigen::Vector3d nv(u(rng), u(rng), u(rng));
    nv.normalize();
    nx[q] = nv.x(), ny[q] = nv.y(), nz[q] = nv.z();
    ov[q] = 1e-7 * (1.5 + u(rng)), reff[q] = 5e-4, meff[q] = 5e-6;
    vx[q] = 0.01 * u(rng), vy[q] = 0.01 * u(rng), vz[q] = 0.01 * u(rng);
    wix[q] = 10 * u(rng), wiy[q] = 10 * u(rng), wiz[q] = 10 * u(rng);
    wjx[q] = 10 * u(rng), wjy[q] = 10 * u(rng), wjz[q] = 10 * u(rng);
    // A history of some steps: spring states below and beyond the limits.
    CoupleHistory& h = alone[q];
    h.started = 1.0, h.approach_speed = 0.001 * u(rng);
    h.rolling_x = 1e-4 * u(rng), h.rolling_y = 1e-4 * u(rng), h.rolling_z = 1e-4 * u(rng);
    h.twist = 0.05 * u(rng), h.mx = 1e-9 * u(rng), h.couple_energy = 1e-13;
    const auto d = std::bit_cast<std::array<double, fields>>(h);
    for (std::size_t f = 0; f < fields; ++f) columns[f * n + q] = d[f];
  }
  ContactLanes c{n,           nx.data(), ny.data(), nz.data(), ov.data(),      reff.data(),
                 meff.data(), vx.data(), vy.data(), vz.data(), fx.data(),      fy.data(),
                 fz.data(),   el.data(), dd.data(), fd.data(), columns.data(), n};
  c.wix = wix.data(), c.wiy = wiy.data(), c.wiz = wiz.data();
  c.wjx = wjx.data(), c.wjy = wjy.data(), c.wjz = wjz.data();
  c.mx = mx.data(), c.my = my.data(), c.mz = mz.data();
  const double dt = 1e-6;
  k.force_lanes(c, dt);
  int capped = 0;
  for (std::size_t q = 0; q < n; ++q) {
    const ContactPoint p{Eigen::Vector3d(nx[q], ny[q], nz[q]), ov[q], reff[q], meff[q],
                         Eigen::Vector3d(vx[q], vy[q], vz[q])};
    Eigen::Vector3d m;
    const ContactForce f =
        k.force(p, alone[q], dt, {wix[q], wiy[q], wiz[q]}, {wjx[q], wjy[q], wjz[q]}, &m);
    const double fs = f.force.norm(), ms = m.norm(), es = std::abs(f.elastic_energy);
    REQUIRE(close(f.force.x(), fx[q], 1e-12, fs));
    REQUIRE(close(f.force.z(), fz[q], 1e-12, fs));
    REQUIRE(close(f.elastic_energy, el[q], 1e-12, es));
    REQUIRE(close(f.friction_dissipated, fd[q], 1e-10, es));
    REQUIRE(close(m.x(), mx[q], 1e-12, ms));
    REQUIRE(close(m.y(), my[q], 1e-12, ms));
    REQUIRE(close(m.z(), mz[q], 1e-12, ms));
    const auto column = [&](double CoupleHistory::*field) {
      return columns[history_field_index(field) * n + q];
    };
    REQUIRE(close(alone[q].rolling_y, column(&CoupleHistory::rolling_y), 1e-12,
                  std::abs(alone[q].rolling_y)));
    REQUIRE(close(alone[q].twist, column(&CoupleHistory::twist), 1e-12, std::abs(alone[q].twist)));
    // A couple wherever the contact pushes (the clamp leaves some lanes without normal force,
    // and so without couple limits).
    const Eigen::Vector3d nv(nx[q], ny[q], nz[q]);
    REQUIRE((m.norm() > 0.0) == (f.force.dot(nv) > 0.0));
    // The rolling spring never exceeds mu_r R* |F_n| (k_r = 2/7 k_n R*^2); count the lanes where
    // it is held at that limit (the rolling angle reset), which the histories are chosen to mix.
    const double k_r = 2.0 / 7.0 * 1e3 * reff[q] * reff[q];
    const double spring =
        k_r * Eigen::Vector3d(alone[q].rolling_x, alone[q].rolling_y, alone[q].rolling_z).norm();
    const double limit = 0.1 * reff[q] * f.force.dot(nv);
    REQUIRE(spring <= (1.0 + 1e-12) * limit);
    capped += spring >= (1.0 - 1e-12) * limit && limit > 0.0;
  }
  INFO("lanes at the rolling limit: " << capped);
  REQUIRE(capped > 0);
  REQUIRE(capped < static_cast<int>(n));
}

TEST_CASE("rolling, constant torque (Ai model A): the distance 7 v0^2 / (10 mu_r g), energy kept",
          "[contact][couples][rolling]") {
  RollingSetup s;
  s.model = RollingModel::constant_torque;
  const RollingResult r = simulate_rolling_sphere(s);
  test::require_constant_torque_rolling(s, r, s.rolling_friction);
  // Nothing rolls on: the sphere ends at rest (the torque limit keeps it from rocking).
  REQUIRE(r.max_late_speed <= 1e-6 * s.speed);
}

TEST_CASE("rolling, spring-dashpot (Ai model C): the distance within 5 %, energy kept",
          "[contact][couples][rolling]") {
  RollingSetup s;
  s.model = RollingModel::spring_dashpot;
  const RollingResult r = simulate_rolling_sphere(s);
  const double predicted = test::rolling_distance(s, s.rolling_friction);
  INFO("distance " << r.distance << " predicted " << predicted << "; energy error "
                   << r.energy_error);
  REQUIRE(std::abs(r.distance / predicted - 1.0) <= 0.05);
  REQUIRE(std::abs(r.energy_error) <= 1e-3);
  // Without a rolling part the sphere rolls on at its speed (no resistance at all).
  s.model = RollingModel::none;
  s.end_time = 0.05;
  const RollingResult free = simulate_rolling_sphere(s);
  INFO("free: distance " << free.distance << " in " << s.end_time << " s");
  REQUIRE(std::abs(free.distance / (s.speed * s.end_time) - 1.0) <= 1e-3);
}

TEST_CASE("rolling, spring-dashpot: a sphere on an incline of tan(theta) < mu_r stays at rest",
          "[contact][couples][rolling]") {
  RollingSetup s;
  s.model = RollingModel::spring_dashpot;
  s.speed = 0.0;
  s.end_time = 0.2;
  const double scale = std::sqrt(s.gravity * s.radius);  // the speed a fall of R reaches
  const double m = Sphere(s.radius, s.density).mass(), k_t = 2.0 / 7.0 * s.stiffness;
  for (double fraction : {0.5, 0.9}) {
    s.incline = std::atan(fraction * s.rolling_friction);
    const RollingResult r = simulate_rolling_sphere(s);
    // The springs take the load and hold it: the tangential one F = m g sin(theta) (by F / k_t),
    // the rolling one the couple R F (turning by R F / k_r, k_r = k_t R^2), so the centre moves
    // F / k_t + R^2 F / k_r = 2 F / k_t downhill; then nothing moves, no creep, no ringing. The
    // load comes at once (the springs start unloaded), so its first swing reaches twice the
    // static couple: at 0.5 mu_r just the limit (the static deflection), at 0.9 mu_r beyond it,
    // where the rolling spring gives way once before it holds.
    const double held = 2.0 * m * s.gravity * std::sin(s.incline) / k_t;
    INFO("tan(theta) = " << fraction << " mu_r: moved " << r.distance << " m (the springs' " << held
                         << " m), largest speed over the last half " << r.max_late_speed << " m/s");
    if (fraction <= 0.5)
      REQUIRE(std::abs(r.distance / held - 1.0) <= 1e-2);
    else
      REQUIRE((r.distance >= held && r.distance <= 1e-3 * s.radius));
    REQUIRE(r.max_late_speed <= 1e-9 * scale);
    s.end_time = 0.4;  // twice as long: not a bit further
    const RollingResult longer = simulate_rolling_sphere(s);
    s.end_time = 0.2;
    INFO("after 0.4 s: moved " << longer.distance << " m");
    REQUIRE(std::abs(longer.distance - r.distance) <= 1e-6 * held);
  }
  // Above mu_r it rolls down.
  s.incline = std::atan(1.5 * s.rolling_friction);
  const RollingResult down = simulate_rolling_sphere(s);
  INFO("tan(theta) = 1.5 mu_r: moved " << down.distance);
  REQUIRE(down.distance > 1e-2 * s.radius);
}

/// Marshall's twisting couple of a sphere resting on the floor: its limit 2/3 mu F_n a [N m]
/// (a = sqrt(R d), d = m g / k_n) and spring k_q = k_t a^2 / 2 [N m/rad] (k_t = 2/7 k_n).
struct Twist {
  double limit, stiffness;
};
Twist twist_at_rest(const RollingSetup& s) {
  const double m = Sphere(s.radius, s.density).mass(), fn = m * s.gravity;
  const double d = fn / s.stiffness, a = std::sqrt(s.radius * d);
  return {2.0 / 3.0 * s.friction * fn * a, 0.5 * (2.0 / 7.0) * s.stiffness * a * a};
}
/// The spin-down time of a sphere spinning at s.spin on the floor under Marshall's twisting
/// couple: sliding from the start at the limit, I w0 / limit, after the spring has wound up to it:
/// the wind-up, limit / k_q of twist at about w0, delays the stop by half its duration.
double twist_stop_time(const RollingSetup& s) {
  const double inertia = 0.4 * Sphere(s.radius, s.density).mass() * s.radius * s.radius;
  const Twist q = twist_at_rest(s);
  return inertia * s.spin / q.limit + 0.5 * q.limit / q.stiffness / s.spin;
}

TEST_CASE("twisting (Marshall): a spinning sphere on a floor stops in I w0 / (2/3 mu F_n a)",
          "[contact][couples][twisting]") {
  for (double spin : {10.0, 100.0}) {
    RollingSetup s;
    s.model = RollingModel::none;
    s.speed = 0.0;
    s.spin = spin;
    s.twisting = true;
    const RollingResult r = simulate_rolling_sphere(s);
    const double predicted = twist_stop_time(s);
    INFO("spin " << spin << ": stop " << r.stop_time << " predicted " << predicted
                 << "; energy error " << r.energy_error);
    REQUIRE(std::abs(r.stop_time / predicted - 1.0) <= 1e-3);
    REQUIRE(std::abs(r.energy_error) <= 1e-3);
  }
}

TEST_CASE(
    "couples: a sphere rolling and spinning at once stops both ways, its energy all in the "
    "report",
    "[contact][couples][rolling][twisting][energy]") {
  // Rolling at v0 (Ai model C) and spinning at w0 about the floor's normal (Marshall): the
  // rolling axis lies in the tangent plane, the spin along the normal, so each couple stops its
  // own motion (the spin in twist_stop_time, as alone). The couples' work is counted in the
  // report's elastic (their springs) and dissipated_friction (the rest) terms: the energy balance
  // closes, and what was dissipated is the kinetic energy the sphere started with,
  // 1/2 m v0^2 + 1/2 I (w_y^2 + w0^2), w_y = v0 / (R - d0 / 2) (the sphere ends at rest, its
  // normal spring as it started). What rotates at the end is the twist's ringing: when the spin
  // stops the twisting spring holds the limit, limit^2 / (2 k_q), and Marshall's dashpot (the
  // driver's) is weak; the rolling spring's is damped at 0.3 of critical.
  RollingSetup s;
  s.model = RollingModel::spring_dashpot;
  s.spin = 10.0;
  s.twisting = true;
  s.end_time = 0.5;  // the spin stops at 0.12 s, the rolling at 0.29 s
  const RollingResult r = simulate_rolling_sphere(s);
  const double m = Sphere(s.radius, s.density).mass(), inertia = 0.4 * m * s.radius * s.radius;
  const double d0 = m * s.gravity / s.stiffness, w_y = s.speed / (s.radius - 0.5 * d0);
  const double kinetic =
      0.5 * m * s.speed * s.speed + 0.5 * inertia * (w_y * w_y + s.spin * s.spin);
  const double rolled = test::rolling_distance(s, s.rolling_friction);
  INFO("spin stop " << r.stop_time << " predicted " << twist_stop_time(s) << "; distance "
                    << r.distance << " predicted " << rolled << "; dissipated " << r.dissipated
                    << " J of " << kinetic << " J; energy error " << r.energy_error
                    << "; at the end speed " << r.final_speed << " m/s, spin " << r.final_spin
                    << " rad/s, rotational energy " << r.kinetic_rotation << " J");
  REQUIRE(std::abs(r.stop_time / twist_stop_time(s) - 1.0) <= 1e-3);
  REQUIRE(std::abs(r.distance / rolled - 1.0) <= 0.05);
  REQUIRE(std::abs(r.energy_error) <= 1e-3);
  REQUIRE(std::abs(r.dissipated / kinetic - 1.0) <= 1e-3);
  const Twist q = twist_at_rest(s);
  const double ringing = q.limit * q.limit / (2.0 * q.stiffness);
  INFO("the twisting spring at its limit: " << ringing << " J");
  REQUIRE(r.kinetic_rotation <= ringing);
  REQUIRE(r.final_speed <= 1e-9 * s.speed);
}

TEST_CASE("couples: the same bits for 1 and 2 threads, and a checkpoint resumes them to the bit",
          "[contact][couples][threads][checkpoint]") {
  const auto law = test::pour_law(RollingSpringDashpot{.rolling_friction = 0.1},
                                  TwistingSpringDashpot{.damping_ratio = 0.3});
  auto make = [&](int threads) { return test::pour_scene(law, threads); };
  const auto one = test::same_bits_on_one_and_two_threads(make);
  const std::size_t steps = test::pour_steps;
  const auto file = std::filesystem::temp_directory_path() / "grains_test_couples.grains";
  auto first = make(1);
  first->set_min_bodies_per_thread(8);
  first->run(steps / 2);
  first->save_checkpoint(file);
  auto second = test::pour_scene(law, 1, false);
  second->set_min_bodies_per_thread(8);
  second->load_checkpoint(file);
  first->run(steps / 2);
  second->run(steps / 2);
  REQUIRE(test::fingerprint(*second) == test::fingerprint(*first));
  REQUIRE(test::fingerprint(*first) == test::fingerprint(*one));
  std::filesystem::remove(file);
}

TEST_CASE("couples: a 300-sphere pour with rolling resistance comes to rest, spins included",
          "[contact][couples][pour][slow]") {
  // Rolling (Ai model C, mu_r = 0.1) and twisting (Marshall's spring, damped at 0.3 of critical)
  // resistance: after 0.5 s the rotational kinetic energy is below 1e-12 of the energy lost.
  const auto law = test::pour_law(RollingSpringDashpot{.rolling_friction = 0.1},
                                  TwistingSpringDashpot{.damping_ratio = 0.3});
  auto s = test::pour_scene(law);
  s->run(static_cast<std::size_t>(0.5 / s->time_step()));
  const EnergyReport e = s->energy();
  INFO("rotational " << e.kinetic_rotation << " J, translational " << e.kinetic_translation
                     << " J, lost " << e.dissipated() << " J");
  REQUIRE(e.kinetic_rotation <= 1e-12 * e.dissipated());
  REQUIRE(e.kinetic_translation <= 1e-12 * e.dissipated());
}

TEST_CASE("couples: time-step limits and bad parameters", "[contact][couples]") {
  Rolls law{{1e3}, {1e-5}, {0.5}};
  law.rolling = {.rolling_friction = 0.1, .stiffness = 1e3};  // a stiff rolling spring
  const ContactScale scale{1e-3, 1e-3, 1e-5, 2500.0, 0.1, 1e-5};
  const TimeStepLimit limit = law.time_step_limit(scale);
  INFO(limit.term << " " << limit.max_dt);
  REQUIRE(limit.term.find("rolling") != std::string::npos);
  law.rolling.stiffness = 0.0;
  REQUIRE(law.time_step_limit(scale).term.find("rolling") == std::string::npos);
  law.rolling.rolling_friction = -1.0;
  REQUIRE_THROWS_WITH(law.validate(), grains_test::contains("rolling_friction (mu_r)"));
  law.rolling.rolling_friction = 0.1;
  law.twisting.damping_ratio = 2.0;
  REQUIRE_THROWS_WITH(law.validate(), grains_test::contains("damping_ratio must lie in [0, 1]"));
  ContactModel<Hooke, Viscous, Frictionless, NoRolling, TwistingSpringDashpot> frictionless{{1e3}};
  REQUIRE_THROWS_WITH(frictionless.prepared(), grains_test::contains("no friction to take"));
}

}  // namespace file_test_couples
