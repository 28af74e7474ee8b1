// Binary collisions through the full step, against the analytic Hertz answers.
#include <cmath>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/drivers/collision.hpp>

#include "grains_test.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_collisions {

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
      const double m1 = 1672.91 * 4.0 / 3.0 * M_PI * 1e-21,
                   m2 = 1672.91 * 4.0 / 3.0 * M_PI * r2 * r2 * r2;
      const double ms = m1 * m2 / (m1 + m2), rs = 1e-7 * r2 / (1e-7 + r2),
                   es = 1e8 / (2 * (1 - 0.09));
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

TEST_CASE("Eq. 5 damping: 1 - e grows as v^(1/5) (Brilliantov et al. 1996)",
          "[contact][restitution]") {
  // Weak viscoelastic damping: 1 - e = C v^{1/5} to leading order, so a 100-fold speed ratio
  // multiplies 1 - e by 100^{1/5} = 2.512; the next order is (1 - e)^2 relative, about 1 % here.
  const HertzMindlin law{
      .young_modulus = 1e8, .poisson_ratio = 0.3, .friction = 0.0, .gamma_n = 2e-11};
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
    CollisionSetup s{
        .radius1 = 1e-7, .radius2 = 1e-7, .density = 1672.91, .speed = 0.02, .angle = th};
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
      CollisionSetup s{.radius1 = 1e-7,
                       .radius2 = 1.5e-7,
                       .density = 1672.91,
                       .speed = 0.02,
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
    CollisionSetup s{.radius1 = 1e-7,
                     .radius2 = 1e-7,
                     .density = 1672.91,
                     .speed = 0.02,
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

TEST_CASE("a friction coefficient near the smallest double acts as none (no NaN)",
          "[contact][hard]") {
  // mu = 1e-300 or a subnormal makes the sliding distance mu (2 - nu) / (2 (1 - nu)) delta
  // underflow to 0 (it made the force NaN: the flag fuzzer found it). The impact must then be the
  // frictionless one: same normal restitution, tangential contact-point velocity kept (the
  // tangential impulse is at most mu (1 + e) m* v_n, ~1e-300 of it), nothing dissipated by
  // friction.
  for (double mu : {1e-300, 4.9e-324}) {
    CollisionSetup s{
        .radius1 = 1e-7, .radius2 = 1e-7, .density = 1672.91, .speed = 0.02, .angle = 0.5};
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

namespace {
/// Restitution of a head-on Hertz impact with Eq. 5's damping from an RK4 integration of
/// m* w' = -F(d, w), d' = w (w > 0 approaching), F = 4/3 E* sqrt(R*) d^{3/2} + 2 gamma_n E* sqrt(R*
/// d) w, clamped at F >= 0 or not, from d = 0 to the return to d = 0 (linear interpolation there).
double rk4_restitution(double ms, double rs, double es, double gamma_n, double v, bool clamp) {
  auto accel = [&](double d, double w) {
    const double dd = std::max(d, 0.0), a = std::sqrt(rs * dd);
    double f = 4.0 / 3.0 * es * a * dd + 2.0 * gamma_n * es * a * w;
    if (clamp) f = std::max(f, 0.0);
    return -f / ms;
  };
  const double tc = 2.868 * std::pow(ms * ms / (rs * es * es * v), 0.2), h = tc / 2e5;
  double d = 0.0, w = v;
  for (int k = 0; k < 2'000'000; ++k) {
    const double k1d = w, k1w = accel(d, w);
    const double k2d = w + 0.5 * h * k1w, k2w = accel(d + 0.5 * h * k1d, w + 0.5 * h * k1w);
    const double k3d = w + 0.5 * h * k2w, k3w = accel(d + 0.5 * h * k2d, w + 0.5 * h * k2w);
    const double k4d = w + h * k3w, k4w = accel(d + h * k3d, w + h * k3w);
    const double dn = d + h / 6 * (k1d + 2 * k2d + 2 * k3d + k4d),
                 wn = w + h / 6 * (k1w + 2 * k2w + 2 * k3w + k4w);
    if (k > 0 && dn <= 0.0) return -(w + (wn - w) * d / (d - dn)) / v;
    d = dn;
    w = wn;
  }
  return std::nan("");
}
}  // namespace

TEST_CASE(
    "Eq. 5 read both ways: clamped at F_n >= 0 and as printed, each as an RK4 integration gives it",
    "[contact][restitution]") {
  // Strong viscoelastic damping (gamma_n / t_c ~ 0.07): at the end of the contact the damping
  // term exceeds the elastic force; clamped, the spheres leave once F_n reaches 0; as printed, the
  // damping pulls them back and they leave slower.
  for (const bool clamp : {true, false}) {
    HertzMindlin law{.young_modulus = 1e8,
                     .poisson_ratio = 0.3,
                     .friction = 0.0,
                     .gamma_n = 1e-9,
                     .steps_per_contact = 200,
                     .clamp_normal_force = clamp};
    CollisionSetup s{.radius1 = 1e-7, .radius2 = 1e-7, .density = 1672.91, .speed = 0.02};
    const auto r = simulate_collision(law, s);
    const double m = 1672.91 * 4.0 / 3.0 * M_PI * 1e-21;
    const double e = rk4_restitution(0.5 * m, 0.5e-7, 1e8 / (2 * (1 - 0.09)), 1e-9, 0.02, clamp);
    INFO((clamp ? "clamped" : "as printed")
         << ": e = " << r.restitution_normal << ", RK4 " << e << ", dt " << r.dt
         << ", energy error " << r.energy_error);
    REQUIRE(r.separated);
    REQUIRE(std::abs(r.restitution_normal - e) <= 0.005 * e);
    // The balance closes in both readings (the pulling force's work is damping work): clamped to
    // the law's stated 3 (dt / t_c)^2; as printed the force ends as sqrt(d) (c ~ sqrt(d)), steeper
    // than the trapezoid resolves, so the error is larger and is required to converge instead.
    const double q = r.dt / r.hertz_duration;
    if (clamp) {
      REQUIRE(std::abs(r.energy_error) <= 3.0 * q * q);
    } else {
      HertzMindlin fine = law;
      fine.steps_per_contact = 800;
      const auto f = simulate_collision(fine, s);
      INFO("as printed, energy error at 800 steps per contact " << f.energy_error);
      REQUIRE(std::abs(f.energy_error) <= 0.25 * std::abs(r.energy_error));
      REQUIRE(std::abs(f.restitution_normal - e) <= 0.001 * e);
    }
  }
  const double m = 1672.91 * 4.0 / 3.0 * M_PI * 1e-21, es = 1e8 / (2 * (1 - 0.09));
  const double clamped = rk4_restitution(0.5 * m, 0.5e-7, es, 1e-9, 0.02, true);
  const double printed = rk4_restitution(0.5 * m, 0.5e-7, es, 1e-9, 0.02, false);
  INFO("RK4: clamped " << clamped << ", as printed " << printed);
  // The readings differ here by 0.009, some 300 times what each differs from its RK4: the test
  // tells them apart.
  REQUIRE(printed < clamped - 0.005);
  // Restitution damping is solved for the clamped force: the printed reading is refused with it.
  HertzMindlin tsuji{
      .young_modulus = 1e8, .poisson_ratio = 0.3, .restitution = 0.5, .clamp_normal_force = false};
  REQUIRE_THROWS_WITH(
      tsuji.validate(),
      Catch::Contains("clamp_normal_force = false with a damping solved for the clamped"));
}

}  // namespace file_test_collisions
