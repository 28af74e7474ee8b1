// HertzMindlin as a single law: formulas at given overlaps, the sliding limit, validation, and
// the restitution-damping relation.
#include <cmath>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/contact/tsuji_restitution.hpp>

#include "grains_test.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_hertz_mindlin {

using namespace grains;

namespace {
constexpr double Y = 1e8, nu = 0.3;
const double Es = Y / (2.0 * (1.0 - nu * nu));
ContactPoint point(double overlap, Eigen::Vector3d v, double R = 5e-8, double m = 3.5e-18) {
  return ContactPoint{Eigen::Vector3d::UnitZ(), overlap, R, m, v};
}
}  // namespace

static_assert(ContactLaw<HertzMindlin>);
static_assert(!ContactLaw<int>);

TEST_CASE("normal force is 4/3 E* sqrt(R*) d^{3/2}, energy 8/15 E* sqrt(R*) d^{5/2}",
          "[contact][hertz]") {
  const HertzMindlin law{
      .young_modulus = Y, .poisson_ratio = nu, .friction = 0.3, .restitution = 1.0};
  for (double d : {1e-13, 1e-11, 1e-9}) {
    HertzMindlin::History h{};
    const auto f = law.force(point(d, Eigen::Vector3d::Zero()), h, 1e-10);
    const double fn = 4.0 / 3.0 * Es * std::sqrt(5e-8) * std::pow(d, 1.5);
    REQUIRE(f.force.z() == Approx(fn).epsilon(1e-12));
    REQUIRE(f.force.head<2>().norm() == 0.0);
    REQUIRE(f.elastic_energy ==
            Approx(8.0 / 15.0 * Es * std::sqrt(5e-8) * std::pow(d, 2.5)).epsilon(1e-12));
  }
}

TEST_CASE("Eq. 5 damping: gamma_n E sqrt(R* d) v_n with E = Y/(1 - nu^2)", "[contact][hertz]") {
  const double g = 1e-9;
  const HertzMindlin law{.young_modulus = Y, .poisson_ratio = nu, .friction = 0.0, .gamma_n = g};
  const double d = 1e-10, v = 0.01;
  HertzMindlin::History h{};
  const auto f = law.force(point(d, Eigen::Vector3d(0, 0, -v)), h, 1e-10);  // approaching
  const double E = Y / (1 - nu * nu);
  const double expected =
      2.0 / 3.0 * E * std::sqrt(5e-8) * std::pow(d, 1.5) + g * E * std::sqrt(5e-8 * d) * v;
  REQUIRE(f.force.z() == Approx(expected).epsilon(1e-12));
  // Separating fast: the damping term would pull; the force is clamped at zero.
  HertzMindlin::History h2{};
  REQUIRE(law.force(point(d, Eigen::Vector3d(0, 0, 1e3)), h2, 1e-10).force.norm() == 0.0);
}

TEST_CASE("tangential force: Mindlin stiffness at small slip, mu F_n at d_t,max",
          "[contact][mindlin]") {
  const double mu = 0.3, d = 1e-9, R = 5e-8, dt = 1e-10;
  const HertzMindlin law{
      .young_modulus = Y, .poisson_ratio = nu, .friction = mu, .restitution = 1.0};
  const double fn = 4.0 / 3.0 * Es * std::sqrt(R) * std::pow(d, 1.5);
  const double G = Y / (2 * (1 + nu)), Gs = G / (2 * (2 - nu));
  const double dmax = mu * d * (2 - nu) / (2 * (1 - nu));
  {  // a tiny tangential displacement: F_t = k_t s with Mindlin's k_t = 8 G* sqrt(R* d)
    HertzMindlin::History h{};
    const double s = 1e-6 * dmax;
    const auto f = law.force(point(d, Eigen::Vector3d(s / dt, 0, 0), R), h, dt);
    REQUIRE(-f.force.x() == Approx(8 * Gs * std::sqrt(R * d) * s).epsilon(1e-5));
    REQUIRE(f.force.z() == Approx(fn).epsilon(1e-12));
  }
  {  // beyond d_t,max: full sliding, |F_t| = mu F_n, the displacement held at d_t,max
    HertzMindlin::History h{};
    const auto f = law.force(point(d, Eigen::Vector3d(0, 3 * dmax / dt, 0), R), h, dt);
    REQUIRE(-f.force.y() == Approx(mu * fn).epsilon(1e-12));
    REQUIRE(std::hypot(h.dtx, h.dty) == Approx(dmax).epsilon(1e-12));
    // Sliding by 2 d_t,max beyond the limit at force mu F_n dissipates about that work.
    REQUIRE(f.friction_dissipated > 0.0);
  }
  {  // half way: F_t = mu F_n (1 - (1/2)^{3/2})
    HertzMindlin::History h{};
    const auto f = law.force(point(d, Eigen::Vector3d(0.5 * dmax / dt, 0, 0), R), h, dt);
    REQUIRE(-f.force.x() == Approx(mu * fn * (1 - std::pow(0.5, 1.5))).epsilon(1e-12));
  }
}

TEST_CASE("tangential displacement turns with the contact plane, keeping its length",
          "[contact][mindlin]") {
  const HertzMindlin law{
      .young_modulus = Y, .poisson_ratio = nu, .friction = 0.3, .restitution = 1.0};
  HertzMindlin::History h{};
  h.dtx = 1e-12;
  ContactPoint p = point(1e-9, Eigen::Vector3d::Zero());
  p.normal = Eigen::Vector3d(0.1, 0, 1).normalized();
  law.force(p, h, 1e-10);
  const Eigen::Vector3d s(h.dtx, h.dty, h.dtz);
  REQUIRE(std::abs(s.dot(p.normal)) <= 1e-15 * s.norm());
  REQUIRE(s.norm() == Approx(1e-12).epsilon(1e-12));
}

TEST_CASE("bad material is refused with a clear message", "[contact][validation]") {
  auto check = [](HertzMindlin law, const char* what) {
    REQUIRE_THROWS_AS(law.validate(), std::invalid_argument);
    REQUIRE_THROWS_WITH(law.validate(), grains_test::contains(what));
  };
  check({.young_modulus = 0.0, .poisson_ratio = 0.3, .friction = 0.3, .restitution = 0.5},
        "young_modulus");
  check({.young_modulus = -1e8, .poisson_ratio = 0.3, .friction = 0.3, .restitution = 0.5},
        "young_modulus");
  check({.young_modulus = 1e8, .poisson_ratio = 0.5, .friction = 0.3, .restitution = 0.5},
        "poisson_ratio");
  check({.young_modulus = 1e8, .poisson_ratio = -1.0, .friction = 0.3, .restitution = 0.5},
        "poisson_ratio");
  check({.young_modulus = 1e8, .poisson_ratio = 0.3, .friction = -0.1, .restitution = 0.5},
        "friction");
  // mu = 1.8e308 overflowed the sliding distance into NaN energies (the flag fuzzer found it).
  check({.young_modulus = 1e8,
         .poisson_ratio = 0.3,
         .friction = 1.7976931348623157e308,
         .restitution = 0.5},
        "friction (mu) must lie in [0, 1e6]");
  REQUIRE_NOTHROW(
      HertzMindlin{.young_modulus = 1e8, .poisson_ratio = 0.3, .friction = 1e6, .restitution = 0.5}
          .validate());
  check({.young_modulus = 1e8, .poisson_ratio = 0.3, .friction = 0.3, .restitution = 0.0},
        "restitution");
  check({.young_modulus = 1e8, .poisson_ratio = 0.3, .friction = 0.3, .restitution = 1.01},
        "restitution");
  check({.young_modulus = 1e8, .poisson_ratio = 0.3, .friction = 0.3}, "either as gamma_n");
  check({.young_modulus = 1e8,
         .poisson_ratio = 0.3,
         .friction = 0.3,
         .gamma_n = 1e-9,
         .restitution = 0.5},
        "not both");
  check({.young_modulus = 1e8, .poisson_ratio = 0.3, .friction = 0.3, .gamma_n = -1e-9}, "gamma_n");
  REQUIRE_NOTHROW(
      HertzMindlin{.young_modulus = 1e8, .poisson_ratio = 0.3, .friction = 0.0, .restitution = 1.0}
          .validate());
}

TEST_CASE("Tsuji damping: e(alpha) is inverted exactly and falls monotonically",
          "[contact][restitution]") {
  double last = 1.0;
  for (double e : {0.95, 0.8, 0.6, 0.4, 0.2, 0.05}) {
    const double a = contact::tsuji_alpha_for_restitution(e);
    REQUIRE(contact::tsuji_restitution(a) == Approx(e).epsilon(1e-8));
    REQUIRE(e < last);
    last = e;
  }
  REQUIRE(contact::tsuji_alpha_for_restitution(1.0) == 0.0);
  REQUIRE_THROWS_AS(contact::tsuji_alpha_for_restitution(0.0), std::invalid_argument);
}

}  // namespace file_test_hertz_mindlin
