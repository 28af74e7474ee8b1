// CoarseLennardJones (Eq. 9) and its shifted-force variant against formulas written out here,
// finite differences of the energy, numerical integrals of the force, and bad input.
#include <cmath>
#include <grains/concepts/long_range_potential.hpp>
#include <grains/concepts/neighbor_search.hpp>
#include <grains/longrange/coarse_lennard_jones.hpp>
#include <grains/longrange/shifted_force_lennard_jones.hpp>
#include <limits>

#include "eq9.hpp"
#include "grains_test.hpp"

namespace file_test_lennard_jones {

using namespace grains;

static_assert(LongRangePotential<CoarseLennardJones>);
static_assert(LongRangePotential<ShiftedForceLennardJones>);
static_assert(!LongRangePotential<int>);
static_assert(!NeighborSearch<CoarseLennardJones>);

namespace {

using grains_test::eq9;

/// ∫_a^b f by composite Simpson with n (even) intervals.
template <class F>
double simpson(F f, double a, double b, int n) {
  const double h = (b - a) / n;
  double s = f(a) + f(b);
  for (int k = 1; k < n; ++k) s += (k % 2 ? 4.0 : 2.0) * f(a + k * h);
  return s * h / 3.0;
}

struct Case {
  double eps, R, m;
};
// The paper's triplets (R_eff = 3.15e-7 m, m = 3) with eps giving forces of order a triplet's
// weight, and a unit-scale case.
constexpr Case cases[] = {{6e-20, 3.15e-7, 3.0}, {1.0, 1.0, 1.0}, {2.5, 0.7, 2.0}};

}  // namespace

TEST_CASE("coarse LJ force is Eq. 9 inside (2 R_eff, 3 R_eff) and zero outside", "[longrange]") {
  for (const Case c : cases) {
    const CoarseLennardJones lj{.epsilon = c.eps, .effective_radius = c.R};
    lj.validate();
    REQUIRE(lj.cutoff() == 3.0 * c.R);
    const double f_scale = std::fabs(eq9(2.0 * c.R * (1 + 1e-12), c.m, c.eps, c.R));
    REQUIRE(f_scale > 0.0);
    for (int k = 1; k < 100; ++k) {
      const double r = c.R * (2.0 + k / 100.0);
      const double expect = eq9(r, c.m, c.eps, c.R);
      REQUIRE(expect < 0.0);  // the window lies in the attractive tail
      REQUIRE(std::fabs(lj.force(r, c.m) - expect) <= 1e-12 * std::fabs(expect));
      const LongRangePair p = lj.pair(r, c.m);
      REQUIRE(std::fabs(p.force_over_r * r - expect) <= 1e-12 * std::fabs(expect));
    }
    for (const double r :
         {0.5 * c.R, 1.999999 * c.R, 2.0 * c.R, 3.0 * c.R, 3.000001 * c.R, 10.0 * c.R}) {
      REQUIRE(lj.force(r, c.m) == 0.0);
      REQUIRE(lj.pair(r, c.m).force_over_r == 0.0);
    }
    // The jumps the paper's definition implies: |F| just inside each edge, 0 outside.
    const double jump_out = std::fabs(eq9(3.0 * c.R * (1 - 1e-12), c.m, c.eps, c.R));
    REQUIRE(std::fabs(jump_out / f_scale - std::pow(2.0 / 3.0, 7)) < 2e-3);  // ~5.9 % of F(2 R_eff)
    REQUIRE(std::fabs(lj.max_force_jump(c.m) - f_scale) <= 1e-9 * f_scale);
    const double v = 0.02, dt = 1e-9;
    REQUIRE(std::fabs(lj.crossing_energy_error_bound(c.m, v, dt) - f_scale * v * dt) <=
            1e-9 * f_scale * v * dt);
  }
}

TEST_CASE("coarse LJ energy is the integral of the force: F = -dV/dr, V continuous",
          "[longrange]") {
  for (const Case c : cases) {
    const CoarseLennardJones lj{.epsilon = c.eps, .effective_radius = c.R};
    const double e_scale = std::fabs(lj.energy(2.0 * c.R, c.m));
    REQUIRE(e_scale > 0.0);
    for (int k = 1; k < 50; ++k) {
      const double r = c.R * (2.0 + k / 50.0);
      const double h = 1e-4 * c.R;
      const double fd = -(lj.energy(r + h, c.m) - lj.energy(r - h, c.m)) / (2.0 * h);
      const double f = lj.force(r, c.m);
      REQUIRE(std::fabs(fd - f) <= 1e-6 * std::fabs(f));
      // V(r) = ∫_r^{3R} F, computed by quadrature of the independent Eq. 9.
      const double integral = simpson([&](double x) { return eq9(x, c.m, c.eps, c.R); }, r,
                                      3.0 * c.R * (1 - 1e-15), 2000);
      REQUIRE(std::fabs(lj.energy(r, c.m) - integral) <= 1e-9 * e_scale);
      REQUIRE(lj.pair(r, c.m).energy == lj.energy(r, c.m));
    }
    // Continuous at both edges, constant inside 2 R_eff (no force there), zero beyond 3 R_eff.
    REQUIRE(std::fabs(lj.energy(3.0 * c.R * (1 - 1e-9), c.m)) <= 1e-7 * e_scale);
    REQUIRE(lj.energy(3.0 * c.R, c.m) == 0.0);
    REQUIRE(lj.energy(5.0 * c.R, c.m) == 0.0);
    REQUIRE(std::fabs(lj.energy(2.0 * c.R * (1 + 1e-9), c.m) - lj.energy(2.0 * c.R, c.m)) <=
            1e-7 * e_scale);
    REQUIRE(lj.energy(1.2 * c.R, c.m) == lj.energy(2.0 * c.R, c.m));
    REQUIRE(lj.energy(2.0 * c.R, c.m) < 0.0);
  }
}

TEST_CASE("shifted-force LJ: Eq. 9 minus F(r_c), continuous at the cut-off", "[longrange]") {
  for (const Case c : cases) {
    const ShiftedForceLennardJones sf{.epsilon = c.eps, .effective_radius = c.R};
    sf.validate();
    const double rc = 3.0 * c.R;
    const double fc = eq9(rc * (1 - 1e-15), c.m, c.eps, c.R);
    const double f_scale = std::fabs(eq9(2.0 * c.R * (1 + 1e-12), c.m, c.eps, c.R));
    const double e_scale = std::fabs(sf.energy(2.0 * c.R, c.m));
    for (int k = 1; k < 50; ++k) {
      const double r = c.R * (2.0 + k / 50.0);
      const double expect = eq9(r, c.m, c.eps, c.R) - fc;
      REQUIRE(std::fabs(sf.force(r, c.m) - expect) <= 1e-9 * f_scale);
      REQUIRE(std::fabs(sf.pair(r, c.m).force_over_r * r - expect) <= 1e-9 * f_scale);
      const double h = 1e-4 * c.R;
      const double fd = -(sf.energy(r + h, c.m) - sf.energy(r - h, c.m)) / (2.0 * h);
      REQUIRE(std::fabs(fd - expect) <= 1e-6 * f_scale);
    }
    // Continuity at r_c: force and energy go to zero as r -> r_c from inside.
    for (const double d : {1e-3, 1e-6, 1e-9}) {
      REQUIRE(std::fabs(sf.force(rc * (1 - d), c.m)) <= 20.0 * d * f_scale);
      REQUIRE(std::fabs(sf.energy(rc * (1 - d), c.m)) <=
              20.0 * d * d * f_scale * c.R + 1e-12 * e_scale);
    }
    REQUIRE(sf.force(rc, c.m) == 0.0);
    REQUIRE(sf.energy(rc, c.m) == 0.0);
    // Only the inner jump is left.
    REQUIRE(std::fabs(sf.max_force_jump(c.m) - (f_scale - std::fabs(fc))) <= 1e-9 * f_scale);
  }
}

TEST_CASE("LJ time-step limit from the largest stiffness", "[longrange][dt]") {
  const double R = 3.15e-7, m = 3.0, eps = 6e-20;
  const double mass = 1672.91 * 39.85e-21;  // one triplet [kg]
  const CoarseLennardJones lj{.epsilon = eps, .effective_radius = R};
  // Independent stiffness at 2 R_eff⁺ from finite differences of Eq. 9.
  const double h = 1e-6 * R, r = 2.0 * R + 2.0 * h;
  const double k_fd = (eq9(r + h, m, eps, R) - eq9(r - h, m, eps, R)) / (2.0 * h);
  REQUIRE(k_fd > 0.0);
  REQUIRE(std::fabs(lj.max_stiffness(m) - k_fd) <= 1e-4 * k_fd);
  const TimeStepLimit lim = lj.time_step_limit(mass, m);
  const double expect = 0.1 / std::sqrt(k_fd / (0.5 * mass));
  REQUIRE(std::fabs(lim.max_dt - expect) <= 1e-4 * expect);
  REQUIRE_THAT(lim.term, grains_test::contains("Lennard-Jones"));
  REQUIRE(lim.max_dt > 1e-6);  // ε of order the weight scale: far from limiting a 1e-9 s step
  // The paper's literal "25 µJ" would need a step below a picosecond: the check must be able to say
  // so.
  const CoarseLennardJones literal{.epsilon = 25e-6, .effective_radius = R};
  REQUIRE(literal.time_step_limit(mass, m).max_dt < 1e-11);
  const ShiftedForceLennardJones sf{.epsilon = eps, .effective_radius = R};
  REQUIRE(std::fabs(sf.time_step_limit(mass, m).max_dt - lim.max_dt) <= 1e-12 * lim.max_dt);
  REQUIRE(std::isinf(
      CoarseLennardJones{.epsilon = 0.0, .effective_radius = R}.time_step_limit(mass, m).max_dt));
  REQUIRE_THROWS_WITH(lj.time_step_limit(0.0, m), grains_test::contains("min_mass"));
}

TEST_CASE("LJ rejects bad parameters with clear errors", "[longrange][errors]") {
  using grains_test::contains;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  REQUIRE_THROWS_WITH((CoarseLennardJones{.epsilon = -1e-20, .effective_radius = 3e-7}.validate()),
                      contains("epsilon must be finite and >= 0"));
  REQUIRE_THROWS_WITH((CoarseLennardJones{.epsilon = nan, .effective_radius = 3e-7}.validate()),
                      contains("epsilon"));
  REQUIRE_THROWS_WITH((CoarseLennardJones{.epsilon = 1e-20, .effective_radius = 0.0}.validate()),
                      contains("effective_radius must be finite and > 0"));
  REQUIRE_THROWS_WITH((CoarseLennardJones{.epsilon = 1e-20, .effective_radius = -3e-7}.validate()),
                      contains("effective_radius"));
  REQUIRE_THROWS_WITH((CoarseLennardJones{.epsilon = 1e-20, .effective_radius = inf}.validate()),
                      contains("effective_radius"));
  REQUIRE_THROWS_WITH(
      (CoarseLennardJones{.epsilon = 1e-20, .effective_radius = 3e-7, .omega_dt = 0.0}.validate()),
      contains("omega_dt"));
  REQUIRE_THROWS_WITH(
      (ShiftedForceLennardJones{.epsilon = -1.0, .effective_radius = 1.0}.validate()),
      contains("grains::ShiftedForceLennardJones: epsilon"));
  REQUIRE_THROWS_WITH(
      (ShiftedForceLennardJones{.epsilon = 1.0, .effective_radius = nan}.validate()),
      contains("effective_radius"));
  REQUIRE_NOTHROW(CoarseLennardJones{.epsilon = 0.0, .effective_radius = 3e-7}.validate());
}

TEST_CASE("Eq. 9's pair kernel from r^2 gives pair(r, m) to rounding", "[long-range]") {
  const grains::CoarseLennardJones lj{.epsilon = 2.5e-20, .effective_radius = 3.15e-7};
  for (const double m : {1.0, 3.0}) {
    const auto k = lj.pair_kernel(m);
    for (int i = 0; i <= 400; ++i) {
      // 0.5 to 3.5 R_eff, stepping over both edges of the window (not onto them).
      const double r = (0.5 + 3.0 * (i + 0.37) / 400.0) * lj.effective_radius;
      const grains::LongRangePair a = lj.pair(r, m), b = k.pair_r2(r * r);
      INFO("m = " << m << ", r / R_eff = " << r / lj.effective_radius);
      CHECK(b.force_over_r == Approx(a.force_over_r).epsilon(1e-13).margin(0.0));
      CHECK(b.energy == Approx(a.energy).epsilon(1e-13).margin(1e-13 * std::abs(k.energy_inner)));
    }
  }
}

TEST_CASE(
    "Eq. 9's pair kernel: beyond the cut-off nothing, inside 2 R_eff and at r = 0 the constant V",
    "[long-range]") {
  const grains::CoarseLennardJones lj{.epsilon = 2.5e-20, .effective_radius = 3.15e-7};
  const auto k = lj.pair_kernel(3.0);
  const double R = lj.effective_radius;
  for (const double r : {3.0 * R, 3.2 * R, 10.0 * R}) {
    CHECK(k.pair_r2(r * r).force_over_r == 0.0);
    CHECK(k.pair_r2(r * r).energy == 0.0);
  }
  for (const double r : {0.0, 1e-3 * R, R, 2.0 * R}) {
    CHECK(k.pair_r2(r * r).force_over_r == 0.0);
    CHECK(k.pair_r2(r * r).energy == lj.energy(2.0 * R, 3.0));
  }
  CHECK(lj.energy(2.0 * R, 3.0) < 0.0);
}

}  // namespace file_test_lennard_jones
