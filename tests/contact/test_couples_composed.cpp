// Couples composed with the other parts of the library: grains::Materials (a rolling coefficient
// per material, mixed per pair or given per pair, the wall's material included) and the implicit
// normal damping (contact::Viscous::implicit, solved by grains::ImplicitDamping), each against
// the rolling distance of Ai et al.'s constant torque, 7 v0^2 / (10 mu_r g); and Materials with
// couples on 1 and 2 threads, to the bit.
#include <cmath>
#include <cstdint>
#include <grains/contact/implicit_damping.hpp>
#include <grains/contact/materials.hpp>
#include <grains/contact/parts/rolling_constant_torque.hpp>
#include <grains/contact/parts/rolling_spring_dashpot.hpp>
#include <grains/contact/parts/twisting_spring_dashpot.hpp>
#include <grains/drivers/rolling_sphere.hpp>
#include <stdexcept>
#include <string>

#include "contact/pour.hpp"
#include "contact/rolling_checks.hpp"
#include "grains_test.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_couples_composed {

using namespace grains;
using namespace grains::contact;

using test::rolling_distance;

TEST_CASE("couples with Materials: each pair of materials rolls with its own mu_r",
          "[contact][couples][materials]") {
  // Two materials that differ only in mu_r (the same k_n, dashpot and mu: those mix to
  // themselves); the floor is material 1. A sphere of material 0 on it rolls with the pair's mix
  // (the mean, 0.06), one of material 1 with 0.08, and a pair law given with set_pair replaces
  // the mix.
  RollingSetup s;
  const auto law = [&](double mu_r) { return rolling_sphere_law(s, RollingConstantTorque{mu_r}); };
  using Law = decltype(law(0.0));
  Materials<Law> two({law(0.04), law(0.08)}, 1);
  struct Case {
    std::uint32_t material;
    double mu_r;
    const char* what;
  };
  auto check = [&](const Materials<Law>& laws, const Case& c) {
    s.material = c.material;
    const RollingResult r = simulate_rolling_sphere_with(s, laws);
    const double predicted = rolling_distance(s, c.mu_r);
    INFO(c.what << ": distance " << r.distance << " predicted " << predicted
                << " (mu_r = " << c.mu_r << "); energy error " << r.energy_error);
    REQUIRE(std::abs(r.distance / predicted - 1.0) <= 1e-3);
    REQUIRE(std::abs(r.energy_error) <= 1e-3);
  };
  // One contact alone through the materials' kernel: its pair's law, couple included. A contact
  // pressed by k_n d = 1e-4 N, body i turning at 10 rad/s about y: the constant torque of the
  // mixed mu_r, mu_r R* F_n against the turn (far below the limit I w / dt that ends a turn).
  {
    const ContactPoint p{Eigen::Vector3d::UnitZ(), 1e-7, 5e-4, 5e-6, Eigen::Vector3d::Zero(),
                         two.prepared().pair(0, 1)};
    const Eigen::Vector3d w_i(0.0, 10.0, 0.0), w_j = Eigen::Vector3d::Zero();
    CoupleHistory h, h_pair;
    Eigen::Vector3d m, m_pair;
    const ContactForce f = two.force(p, h, 1e-6, w_i, w_j, &m);
    const ContactForce f_pair = two.pair_law(0, 1).force(p, h_pair, 1e-6, w_i, w_j, &m_pair);
    INFO("couple " << m.transpose() << " N m, force " << f.force.transpose() << " N");
    REQUIRE(f.force == f_pair.force);
    REQUIRE(m == m_pair);
    REQUIRE(grains_test::close(m.y(), -0.06 * 5e-4 * (s.stiffness * 1e-7), 1e-12, 0.0));
    REQUIRE(m.x() == 0.0);
    REQUIRE(m.z() == 0.0);
  }
  check(two, {0, 0.06, "material 0 on the floor's 1 (mixed)"});
  check(two, {1, 0.08, "material 1 on its own"});
  two.set_pair(0, 1, law(0.1));
  check(two, {0, 0.1, "material 0 on 1, the pair's law given"});
  check(two, {1, 0.08, "material 1 on its own, untouched by the pair law"});
  // One material is the law itself: the same distance to the bit.
  s.material = 0;
  const RollingResult alone = simulate_rolling_sphere_with(s, law(0.05));
  const RollingResult one = simulate_rolling_sphere_with(s, Materials<Law>({law(0.05)}));
  REQUIRE(one.distance == alone.distance);
  REQUIRE(one.stop_time == alone.stop_time);
  // A bad mu_r in one material is refused before any step, named with its material.
  Materials<Law> bad({law(0.04), law(-1.0)});
  REQUIRE_THROWS_WITH(
      simulate_rolling_sphere_with(s, bad),
      grains_test::contains("material 1") && grains_test::contains("rolling_friction"));
}

TEST_CASE(
    "couples with the implicit damping: a rolling sphere under a stiff dashpot rolls the "
    "analytic distance",
    "[contact][couples][stiff]") {
  // A normal dashpot of 20 x critical (c = 2 zeta sqrt(m k_n), zeta = 20): at the scene's elastic
  // step (the pair contact duration pi sqrt(m / (2 k_n)) / 30), c dt / m = 3.0, past explicit
  // stability (2), and the explicit damping limit 0.07 m / c is 42 x shorter. Integrated
  // implicitly it runs at the elastic step, and the rolling couple, taking |F_n| = F_el + the
  // solve's damping force (m g at rest), stops the sphere where the constant torque does.
  RollingSetup s;
  s.damping_ratio = 20.0;
  auto law = rolling_sphere_law(s, RollingConstantTorque{s.rolling_friction});
  const double m = Sphere(s.radius, s.density).mass_properties().mass;
  // The scene's scale: a sphere on the floor, at the driver's expected impact speed.
  ContactScale scale{s.radius, s.radius, m, s.density, s.speed, m};
  scale.sphere_pairs = false;
  const TimeStepLimit explicit_limit = law.time_step_limit(scale);
  law.damping.implicit = true;
  const RollingResult r = simulate_rolling_sphere_with(s, law, ImplicitDamping{});
  INFO("explicit: " << explicit_limit.term << " " << explicit_limit.max_dt
                    << " s; implicit: " << r.limit.term << " " << r.dt << " s");
  REQUIRE(explicit_limit.term.find("damping limit") != std::string::npos);
  REQUIRE(r.limit.term.find("damping") == std::string::npos);
  REQUIRE(r.dt > 10.0 * explicit_limit.max_dt);
  test::require_constant_torque_rolling(s, r, s.rolling_friction);
  // The same law in a scene without the implicit solve is refused before any step, naming the
  // policy to add (it would run with no normal damping at all).
  REQUIRE_THROWS_WITH(simulate_rolling_sphere_with(s, law),
                      grains_test::contains("grains::ImplicitDamping"));
}

TEST_CASE("couples with Materials: the same bits for 1 and 2 threads",
          "[contact][couples][materials][threads]") {
  // The pour of tests/contact/pour.hpp with two materials of mu_r 0.1 and 0.2 (and twisting),
  // alternating by body, on walls of the second: every pass on every thread.
  using Law = test::PourLaw<RollingSpringDashpot, TwistingSpringDashpot>;
  const Law a = test::pour_law(RollingSpringDashpot{.rolling_friction = 0.1},
                               TwistingSpringDashpot{.damping_ratio = 0.3});
  Law b = a;
  b.rolling.rolling_friction = 0.2;
  const Materials<Law> two({a, b}, 1);
  test::same_bits_on_one_and_two_threads([&](int threads) {
    auto sim = test::pour_scene(two, threads);
    for (std::size_t i = 0; i < sim->body_count(); ++i)
      sim->set_material(i, static_cast<std::uint32_t>(i % 2));
    return sim;
  });
}

}  // namespace file_test_couples_composed
