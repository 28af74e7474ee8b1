// Binary collisions through the full step, against the analytic Hertz answers.
#include "grains_test.hpp"

#include <grains/contact/collision.hpp>
#include <grains/contact/hertz_mindlin.hpp>

#include <cmath>

using namespace grains;
using grains::contact::CollisionSetup;
using grains::contact::simulate_collision;

namespace {
// The paper's material (Table 1), radii 0.1 um.
HertzMindlin paper_material(std::optional<double> e, double mu = 0.3) {
  return HertzMindlin{.young_modulus = 1e8, .poisson_ratio = 0.3, .friction = mu, .restitution = e};
}
}  // namespace

TEST_CASE("elastic head-on impact lasts 2.87 (m*^2 / (R* E*^2 v))^(1/5)", "[contact][hertz]") {
  const HertzMindlin law = paper_material(1.0);
  for (double v : {0.002, 0.02, 0.2}) {
    for (double r2 : {1e-7, 2e-7}) {
      CollisionSetup s{.radius1 = 1e-7, .radius2 = r2, .density = 1672.91, .speed = v};
      const auto r = simulate_collision(law, s);
      // Independent of the law's own helper: m*, R*, E* from the set-up.
      const double m1 = 1672.91 * 4.0 / 3.0 * M_PI * 1e-21, m2 = 1672.91 * 4.0 / 3.0 * M_PI * r2 * r2 * r2;
      const double ms = m1 * m2 / (m1 + m2), rs = 1e-7 * r2 / (1e-7 + r2), es = 1e8 / (2 * (1 - 0.09));
      const double tc = 2.868 * std::pow(ms * ms / (rs * es * es * v), 0.2);
      INFO("v = " << v << " r2 = " << r2 << " t_c = " << r.contact_duration << " analytic " << tc
                  << " dt = " << r.dt);
      REQUIRE(r.separated);
      REQUIRE(std::abs(r.contact_duration - tc) <= 0.01 * tc);
      // Undamped: the spheres leave as fast as they came.
      REQUIRE(std::abs(r.restitution_normal - 1.0) <= 2e-3);
      // Largest overlap of an elastic impact: (15 m* v^2 / (16 E* sqrt(R*)))^(2/5).
      const double dm = std::pow(15 * ms * v * v / (16 * es * std::sqrt(rs)), 0.4);
      REQUIRE(std::abs(r.max_overlap - dm) <= 0.01 * dm);
      const double q = r.dt / r.hertz_duration;
      REQUIRE(std::abs(r.energy_error) <= 3.0 * q * q);
    }
  }
}

TEST_CASE("the restitution that comes out is the restitution asked for", "[contact][restitution]") {
  // At the step the law's own limits choose (30 steps per elastic contact time, and c dt / m* <=
  // 0.07 for strongly damped contacts), over two decades of impact speed.
  for (double e : {0.05, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99}) {
    for (double v : {0.002, 0.02, 0.2}) {
      CollisionSetup s{.radius1 = 1e-7, .radius2 = 1e-7, .density = 1672.91, .speed = v};
      const auto r = simulate_collision(paper_material(e), s);
      INFO("e = " << e << " v = " << v << " measured " << r.restitution_normal << " dt " << r.dt);
      REQUIRE(std::abs(r.restitution_normal - e) <= 0.01 * e);
      // The balance holds to the stated tolerance 3 (dt / t_c)^2 of the impact energy.
      const double q = r.dt / r.hertz_duration;
      REQUIRE(std::abs(r.energy_error) <= 3.0 * q * q);
      REQUIRE(std::abs(r.dissipated_damping - (r.kinetic_before - r.kinetic_after)) <=
              3.0 * q * q * r.kinetic_before);
    }
  }
}

TEST_CASE("Eq. 5 damping: 1 - e grows as v^(1/5) (Brilliantov et al. 1996)", "[contact][restitution]") {
  // Weak viscoelastic damping: 1 - e = C v^{1/5} to leading order, so a 100-fold speed ratio
  // multiplies 1 - e by 100^{1/5} = 2.512; the next order is (1 - e)^2 relative, about 1 % here.
  const HertzMindlin law{.young_modulus = 1e8, .poisson_ratio = 0.3, .friction = 0.0, .gamma_n = 2e-11};
  CollisionSetup slow{.radius1 = 1e-7, .radius2 = 1e-7, .density = 1672.91, .speed = 0.002};
  CollisionSetup fast = slow;
  fast.speed = 0.2;
  HertzMindlin fine = law;
  fine.steps_per_contact = 100;
  const auto a = simulate_collision(fine, slow), b = simulate_collision(fine, fast);
  INFO("e(0.002) = " << a.restitution_normal << " e(0.2) = " << b.restitution_normal);
  REQUIRE(a.restitution_normal < 1.0);
  REQUIRE(b.restitution_normal < a.restitution_normal);
  const double ratio = (1 - b.restitution_normal) / (1 - a.restitution_normal);
  REQUIRE(ratio == Approx(std::pow(100.0, 0.2)).epsilon(0.03));
}

TEST_CASE("oblique impact in gross sliding: tangential impulse mu (1 + e) m* v_n, spin follows",
          "[contact][mindlin]") {
  // Equal solid spheres sliding throughout the contact: the contact-point tangential velocity
  // changes by 7/2 mu (1 + e_n) v_n (impulse mu P_n acting at the lever arm R of both spheres,
  // R^2 / I = 5 / (2 m)), so e_t = -1 + 7/2 mu (1 + e_n) / tan(angle) (Walton's sliding regime).
  for (double deg : {65.0, 75.0, 85.0}) {
    const double mu = 0.3, th = deg * M_PI / 180.0;
    CollisionSetup s{.radius1 = 1e-7, .radius2 = 1e-7, .density = 1672.91, .speed = 0.02, .angle = th};
    const auto r = simulate_collision(paper_material(0.5, mu), s);
    const double expected = -1.0 + 3.5 * mu * (1.0 + r.restitution_normal) / std::tan(th);
    INFO("angle " << deg << " e_n " << r.restitution_normal << " e_t " << r.restitution_tangential
                  << " expected " << expected);
    REQUIRE(std::abs(r.restitution_normal - 0.5) <= 0.01 * 0.5);
    REQUIRE(std::abs(r.restitution_tangential - expected) <= 0.01 * std::abs(expected));
    REQUIRE(r.dissipated_friction > 0.0);
    const double q = r.dt / r.hertz_duration;
    REQUIRE(std::abs(r.energy_error) <= 3.0 * q * q);
  }
}

TEST_CASE("elastic frictional impacts conserve energy (nothing dissipated, nothing gained)",
          "[contact][energy]") {
  // e = 1 and mu = 0: kinetic energy before = after; with mu > 0 the balance includes friction.
  for (double deg : {0.0, 30.0, 60.0}) {
    for (double mu : {0.0, 0.3}) {
      CollisionSetup s{.radius1 = 1e-7, .radius2 = 1.5e-7, .density = 1672.91, .speed = 0.02,
                       .angle = deg * M_PI / 180.0};
      const auto r = simulate_collision(paper_material(1.0, mu), s);
      const double q = r.dt / r.hertz_duration;
      INFO("angle " << deg << " mu " << mu << " energy error " << r.energy_error);
      REQUIRE(std::abs(r.energy_error) <= 3.0 * q * q);
      REQUIRE(r.dissipated_damping == 0.0);
      if (mu == 0.0) REQUIRE(std::abs(r.kinetic_after / r.kinetic_before - 1.0) <= 3.0 * q * q);
    }
  }
}

TEST_CASE("grazing impacts (overlap -> 0) stay finite and balanced", "[contact][hard]") {
  // The sqrt(d) terms have unbounded derivatives at d = 0; at 89.9 degrees the overlap is ~1e-6 of
  // the head-on one and the contact lasts only a few steps.
  for (double deg : {89.0, 89.9, 89.99}) {
    CollisionSetup s{.radius1 = 1e-7, .radius2 = 1e-7, .density = 1672.91, .speed = 0.02,
                     .angle = deg * M_PI / 180.0};
    const auto r = simulate_collision(paper_material(0.5), s);
    INFO("angle " << deg << " overlap " << r.max_overlap << " e_n " << r.restitution_normal);
    REQUIRE(r.separated);
    REQUIRE(std::isfinite(r.restitution_normal));
    REQUIRE(std::isfinite(r.energy_error));
    REQUIRE(r.max_overlap >= 0.0);
    REQUIRE(r.max_overlap < 1e-3 * 1e-7);
    // Kinetic energy can only be lost, up to the integrator's tolerance.
    const double q = r.dt / r.hertz_duration;
    REQUIRE(r.kinetic_after <= r.kinetic_before * (1.0 + 3.0 * q * q));
    REQUIRE(std::abs(r.energy_error) <= 3.0 * q * q);
  }
}

TEST_CASE("a friction coefficient near the smallest double acts as none (no NaN)", "[contact][hard]") {
  // mu = 1e-300 or a subnormal makes the sliding distance mu (2 - nu) / (2 (1 - nu)) delta
  // underflow to 0 (it made the force NaN: the flag fuzzer found it). The impact must then be the
  // frictionless one: same normal restitution, tangential contact-point velocity kept (the
  // tangential impulse is at most mu (1 + e) m* v_n, ~1e-300 of it), nothing dissipated by friction.
  for (double mu : {1e-300, 4.9e-324}) {
    CollisionSetup s{.radius1 = 1e-7, .radius2 = 1e-7, .density = 1672.91, .speed = 0.02, .angle = 0.5};
    const auto r = simulate_collision(paper_material(0.5, mu), s);
    const auto none = simulate_collision(paper_material(0.5, 0.0), s);
    INFO("mu " << mu << " e_n " << r.restitution_normal << " e_t " << r.restitution_tangential);
    REQUIRE(std::isfinite(r.energy_error));
    REQUIRE(std::isfinite(r.dissipated_friction));
    REQUIRE(std::abs(r.dissipated_friction) <= 1e-250 * r.kinetic_before);
    REQUIRE(r.restitution_normal == Approx(none.restitution_normal).epsilon(1e-12));
    REQUIRE(r.restitution_tangential == Approx(none.restitution_tangential).epsilon(1e-12));
  }
}
