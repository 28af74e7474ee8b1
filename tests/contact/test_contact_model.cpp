// Contact laws assembled from parts (grains::ContactModel): HertzMindlin is its composition, and
// a linear spring-dashpot with a Coulomb-limited spring, written as one line, against the
// analytic and independently integrated answers.
#include <cmath>
#include <grains/contact/contact_model.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/contact/parts/coulomb_spring.hpp>
#include <grains/contact/parts/hertz.hpp>
#include <grains/contact/parts/hooke.hpp>
#include <grains/contact/parts/mindlin_deresiewicz.hpp>
#include <grains/contact/parts/none.hpp>
#include <grains/contact/parts/restitution.hpp>
#include <grains/contact/parts/viscous.hpp>
#include <grains/drivers/collision.hpp>
#include <random>

#include "grains_test.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_contact_model {

using namespace grains;
using grains::contact::CollisionSetup;
using grains::contact::simulate_collision;

namespace {

// The linear spring-dashpot with a Coulomb-limited tangential spring: one line.
using LinearSpringDashpot = ContactModel<contact::Hooke, contact::Viscous, contact::CoulombSpring>;

static_assert(ContactLaw<LinearSpringDashpot>);
static_assert(ContactLaw<ContactModel<contact::Hooke, contact::Undamped>>);
static_assert(LaneContactKernel<LinearSpringDashpot::Prepared, LinearSpringDashpot::History>);

constexpr double radius = 1e-7, density = 1672.91;  // [m], [kg/m^3]
const double mass = density * 4.0 / 3.0 * M_PI * radius * radius * radius;
const double mstar = 0.5 * mass;
constexpr double k_n = 0.01;  // [N/m]: an overlap of 1 % of R* at 0.02 m/s

/// Head-on impact of two spheres with the clamped linear spring-dashpot, m* x'' = -max(0, k x +
/// c x'), integrated with RK4 at 1e5 steps per contact: (restitution, duration).
std::pair<double, double> spring_dashpot_rk4(double c, double v0) {
  const double h = M_PI * std::sqrt(mstar / k_n) / 1e5;
  auto acc = [&](double x, double v) { return -std::max(0.0, k_n * x + c * v) / mstar; };
  double x = 0.0, v = v0, t = 0.0;
  for (;;) {
    const double k1x = v, k1v = acc(x, v);
    const double k2x = v + 0.5 * h * k1v, k2v = acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
    const double k3x = v + 0.5 * h * k2v, k3v = acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
    const double k4x = v + h * k3v, k4v = acc(x + h * k3x, v + h * k3v);
    const double xn = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x),
                 vn = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (xn <= 0.0 && t > 0.0) return {-vn / v0, t + h * x / (x - xn)};
    x = xn, v = vn, t += h;
  }
}

}  // namespace

TEST_CASE(
    "HertzMindlin is the composition ContactModel<Hertz, Restitution or Viscous, "
    "MindlinDeresiewicz>",
    "[contact][model]") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (bool eq5 : {false, true}) {
    HertzMindlin law{.young_modulus = 1e8, .poisson_ratio = 0.3, .friction = 0.3};
    if (eq5)
      law.gamma_n = 2e-9;
    else
      law.restitution = 0.5;
    const ContactModel<contact::Hertz, contact::Restitution, contact::MindlinDeresiewicz> tsuji{
        {1e8, 0.3}, {0.5}, {0.3}};
    const ContactModel<contact::Hertz, contact::Viscous, contact::MindlinDeresiewicz> viscous{
        {1e8, 0.3}, {2e-9}, {0.3}};
    HertzMindlin::History h1{}, h2{};
    for (int step = 0; step < 200; ++step) {
      const Eigen::Vector3d n = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
      const ContactPoint p{n, 1e-9 * (1.0 + u(rng)), 5e-8, 3.5e-18,
                           0.02 * Eigen::Vector3d(u(rng), u(rng), u(rng))};
      const ContactForce a = law.force(p, h1, 5e-10);
      const ContactForce b = eq5 ? viscous.force(p, h2, 5e-10) : tsuji.force(p, h2, 5e-10);
      REQUIRE(a.force == b.force);
      REQUIRE(a.elastic_energy == b.elastic_energy);
      REQUIRE(a.damping_dissipated == b.damping_dissipated);
      REQUIRE(a.friction_dissipated == b.friction_dissipated);
    }
    const ContactScale scale{1e-7, 2e-7, 7e-18, 1672.91, 0.02, 5.6e-17};
    const TimeStepLimit la = law.time_step_limit(scale);
    const TimeStepLimit lb = eq5 ? viscous.time_step_limit(scale) : tsuji.time_step_limit(scale);
    CHECK(la.max_dt == lb.max_dt);
    CHECK(la.term == lb.term);
  }
}

TEST_CASE("Hooke without damping: the impact lasts pi sqrt(m*/k) and is elastic",
          "[contact][model]") {
  const ContactModel<contact::Hooke, contact::Undamped> law{{k_n}, {}};
  for (double v : {0.005, 0.02}) {
    const auto r = simulate_collision(
        law, CollisionSetup{.radius1 = radius, .radius2 = radius, .density = density, .speed = v});
    const double tc = M_PI * std::sqrt(mstar / k_n);
    INFO("v = " << v << ": t_c " << r.contact_duration << " analytic " << tc);
    REQUIRE(r.separated);
    CHECK(std::abs(r.contact_duration - tc) <= 0.01 * tc);
    CHECK(std::abs(r.restitution_normal - 1.0) <= 2e-3);
    CHECK(std::abs(r.max_overlap - v * std::sqrt(mstar / k_n)) <=
          0.01 * v * std::sqrt(mstar / k_n));
    CHECK(std::abs(r.energy_error) <= 1e-3);
  }
}

/// |x - ref| / ref.
double rel(double x, double ref) { return std::abs(x - ref) / std::abs(ref); }

/// A head-on impact at the law's own step and at a quarter of it. The linear dashpot's force
/// jumps to c v at first touch, so the impact is first order in dt (about 2 % in e at the default
/// 30 steps per contact): checked as convergence, the quarter step at least 3x closer (first
/// order: 4x) and within 0.5 %.
template <class Law>
void check_convergence(const Law& law, double v, double e_ref, double t_ref) {
  CollisionSetup s{.radius1 = radius, .radius2 = radius, .density = density, .speed = v};
  const auto coarse = simulate_collision(law, s);
  s.dt = coarse.dt / 4.0;
  const auto fine = simulate_collision(law, s);
  INFO("e: " << coarse.restitution_normal << " at dt " << coarse.dt << ", "
             << fine.restitution_normal << " at dt/4, reference " << e_ref << "; t_c "
             << coarse.contact_duration << ", " << fine.contact_duration << ", reference "
             << t_ref);
  REQUIRE(coarse.separated);
  REQUIRE(fine.separated);
  CHECK(rel(coarse.restitution_normal, e_ref) <= 0.025);
  CHECK(rel(fine.restitution_normal, e_ref) <=
        std::max(rel(coarse.restitution_normal, e_ref) / 3.0, 2e-4));
  CHECK(rel(fine.restitution_normal, e_ref) <= 0.005);
  if (t_ref > 0.0) CHECK(rel(fine.contact_duration, t_ref) <= 0.005);
  // The energy balance: what left the motion went to damping (head-on: no friction).
  CHECK(std::abs(fine.energy_error) <= 5e-3);
}

TEST_CASE("the linear spring-dashpot against its integrated equation of motion and its closed form",
          "[contact][model]") {
  for (double zeta : {0.05, 0.2, 0.5}) {
    // c = gamma_n k = 2 zeta sqrt(m* k).
    const double c = 2.0 * zeta * std::sqrt(mstar * k_n);
    const auto [e_ref, t_ref] = spring_dashpot_rk4(c, 0.02);
    INFO("zeta = " << zeta);
    check_convergence(LinearSpringDashpot{{k_n}, {c / k_n}, {0.3}}, 0.02, e_ref, t_ref);
    // The closed form the restitution part inverts (contact/parts/hooke.hpp) is the same motion.
    CHECK(std::abs(contact::hooke_restitution(zeta) - e_ref) <= 1e-6);
  }
}

TEST_CASE("Hooke with a restitution part: the restitution that comes out is the one asked for",
          "[contact][model]") {
  for (double e : {0.3, 0.5, 0.9}) {
    INFO("e = " << e);
    check_convergence(ContactModel<contact::Hooke, contact::Restitution>{{k_n}, {e}}, 0.01, e, 0.0);
  }
  CHECK_THROWS_WITH((ContactModel<contact::Hooke, contact::Restitution>{{k_n}, {0.1}}.prepared()),
                    grains_test::contains("critically damped"));
}

TEST_CASE(
    "an oblique impact that slides throughout: the contact point's tangential speed drops by "
    "7/2 mu (1 + e) v_n",
    "[contact][model]") {
  // Solid spheres, Coulomb sliding for the whole contact: the tangential impulse is mu times the
  // normal one, (1 + e) m* v_n; it slows the centres (1/m*) and spins both spheres up
  // (r x J / I with I = 2/5 m r^2): the contact point's tangential velocity changes by
  // (1 + 5/2) mu (1 + e) v_n.
  const double mu = 0.1, angle = 60.0 * M_PI / 180.0, v = 0.02;
  const double vn = v * std::cos(angle), ut = v * std::sin(angle);
  auto check = [&](const auto& law, const char* name) {
    const auto r = simulate_collision(
        law,
        CollisionSetup{
            .radius1 = radius, .radius2 = radius, .density = density, .speed = v, .angle = angle});
    // (e_t = -u'_t / u_t: the contact point keeps sliding forwards, e_t < 0.)
    const double expected = -(1.0 - 3.5 * mu * (1.0 + r.restitution_normal) * vn / ut);
    INFO(name << ": e_t " << r.restitution_tangential << " expected " << expected << " (e_n "
              << r.restitution_normal << ")");
    CHECK(std::abs(r.restitution_tangential - expected) <= 0.005);  // (measured 0.0016 and 0.0005)
  };
  check(LinearSpringDashpot{{k_n}, {0.2 * std::sqrt(mstar / k_n)}, {mu}}, "Hooke + Coulomb spring");
  check(
      ContactModel<contact::Hertz, contact::Restitution, contact::MindlinDeresiewicz>{
          {1e8, 0.3}, {0.8}, {mu}},
      "Hertz + Mindlin-Deresiewicz");
}

TEST_CASE("a part's bad parameter is refused with its name", "[contact][model]") {
  CHECK_THROWS_WITH((LinearSpringDashpot{{-1.0}, {0.0}, {0.3}}.validate()),
                    grains_test::contains("Hooke: stiffness must be positive"));
  CHECK_THROWS_WITH((LinearSpringDashpot{{k_n}, {0.0}, {0.3, 0.0}}.validate()),
                    grains_test::contains("stiffness_ratio"));
  CHECK_THROWS_WITH((LinearSpringDashpot{{k_n}, {-1.0}, {0.3}}.validate()),
                    grains_test::contains("gamma_n"));
}

}  // namespace file_test_contact_model
