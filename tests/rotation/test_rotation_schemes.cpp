// Every rotation scheme against exact answers: the 1-rad turn in both frames, rest, the symmetric
// top and its convergence order, unit versus SI micro-grain scaling, fast spin, extreme inertia.
#include <cmath>
#include <limits>

#include "grains_test.hpp"
#include "rotation/exact_top.hpp"
#include "rotation/schemes.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_rotation_schemes {

using namespace grains;
using grains_test::angle_between;

static_assert(RotationIntegrator<ImplicitQuaternionLeapfrog>);
static_assert(RotationIntegrator<NoSquish>);
static_assert(RotationIntegrator<FinchamLeapfrog>);
static_assert(RotationIntegrator<ExplicitEuler>);
static_assert(RotationIntegrator<DefaultRotation>);
static_assert(RotationIntegrator<grains_test::IqaFixed3>);
static_assert(!RotationIntegrator<int>);
static_assert(!RotationIntegrator<RotationBatch>);

#define GRAINS_ALL_SCHEMES \
  ImplicitQuaternionLeapfrog, grains_test::IqaFixed3, NoSquish, FinchamLeapfrog, ExplicitEuler
#define GRAINS_SECOND_ORDER_SCHEMES \
  ImplicitQuaternionLeapfrog, grains_test::IqaFixed3, NoSquish, FinchamLeapfrog

TEMPLATE_TEST_CASE("omega = (0,0,1) for 100 steps of 0.01 turns 1 rad about body z, in both frames",
                   "[rotation]", GRAINS_ALL_SCHEMES) {
  // Start turned 90 degrees about world x, so body z points along world -y: a body/world mix-up
  // turns about the wrong axis, a factor-of-2 slip turns 0.5 or 2 rad.
  const Eigen::Quaterniond q0(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()));
  RigidBodyRun<TestType> run(TestType{}, 0.01);
  run.add_body({1.0, 2.0, 3.0}, {0.0, 0.0, 1.0}, q0);
  run.run(100);
  const Eigen::Quaterniond body = q0 * grains_test::qexp(Eigen::Vector3d::UnitZ(), 1.0);
  const Eigen::Quaterniond world = grains_test::qexp(-Eigen::Vector3d::UnitY(), 1.0) * q0;
  // Each scheme's per-step angle error about a principal axis is at most (|ω|Δt)³/12 (explicit
  // chord 2 atan(Δt/2), implicit chord 2 asin(Δt/2); NO_SQUISH is exact): 100 steps add up.
  const double bound = 100 * std::pow(0.01, 3) / 12 + 1e-13;
  CHECK(angle_between(run.orientation(0), body) <= bound);
  CHECK(angle_between(run.orientation(0), world) <= bound);
  // Rounding only (Fincham rotates L between frames each step: a few ulps per step).
  CHECK((run.omega_body(0) - Eigen::Vector3d(0, 0, 1)).norm() <= 1e-13);
  CHECK((run.omega_world(0) - Eigen::Vector3d(0, -1, 0)).norm() <= 1e-13);
}

TEMPLATE_TEST_CASE("a body at rest stays exactly at rest", "[rotation]", GRAINS_ALL_SCHEMES) {
  const Eigen::Quaterniond q0 = grains_test::generic_orientation();
  RigidBodyRun<TestType> run(TestType{}, 0.01);
  run.add_body({1.0, 2.0, 3.0}, Eigen::Vector3d::Zero(), q0);
  run.initialize();
  const Eigen::Quaterniond start = run.orientation(0);
  run.run(1000);
  CHECK(run.omega_body(0) == Eigen::Vector3d::Zero());
  // Zero rotation is exact; at most a renormalisation may touch the last bit.
  CHECK((run.orientation(0).coeffs() - start.coeffs()).cwiseAbs().maxCoeff() <=
        2 * std::numeric_limits<double>::epsilon());
  CHECK(run.last_report().not_converged == 0);
}

TEMPLATE_TEST_CASE("ImplicitQuaternionLeapfrog and NoSquish keep a body at rest bit for bit",
                   "[rotation]", ImplicitQuaternionLeapfrog, NoSquish) {
  const Eigen::Quaterniond q0 = grains_test::generic_orientation();
  RigidBodyRun<TestType> run(TestType{}, 0.01);
  run.add_body({1.0, 2.0, 3.0}, Eigen::Vector3d::Zero(), q0);
  run.initialize();
  const Eigen::Quaterniond start = run.orientation(0);
  run.run(1000);
  CHECK(run.orientation(0).coeffs() == start.coeffs());
}

namespace {
// Symmetric top I = (3, 3, 9), L_body(0) = (0, 5, 7), over t in [0, 10].
template <class Scheme>
double symmetric_top_error(double dt, double A = 3.0, double C = 9.0,
                           Eigen::Vector3d w0 = {0.0, 5.0 / 3.0, 7.0 / 9.0}) {
  const Eigen::Quaterniond q0 = grains_test::generic_orientation();
  RigidBodyRun<Scheme> run(Scheme{}, dt);
  run.add_body({A, A, C}, w0, q0);
  const auto steps = static_cast<std::size_t>(std::llround(10.0 / dt));
  double worst = 0.0;
  for (std::size_t n = 1; n <= steps; ++n) {
    run.step();
    worst = std::max(worst, angle_between(run.orientation(0),
                                          grains_test::symmetric_top(A, C, w0, q0, run.time())));
  }
  return worst;
}
}  // namespace

TEMPLATE_TEST_CASE("symmetric top: orientation error falls fourfold per halving of dt",
                   "[rotation][order]", GRAINS_SECOND_ORDER_SCHEMES) {
  // |ω| = 1.84 rad/s, so dt = 0.02 .. 0.005 is |ω| dt = 0.037 .. 0.009: well inside the
  // asymptotic range, where a second-order error ratio is 4 up to O(dt²) corrections.
  const double e1 = symmetric_top_error<TestType>(0.02);
  const double e2 = symmetric_top_error<TestType>(0.01);
  const double e3 = symmetric_top_error<TestType>(0.005);
  INFO("errors " << e1 << " " << e2 << " " << e3);
  CHECK(e1 / e2 == Approx(4.0).epsilon(0.1));
  CHECK(e2 / e3 == Approx(4.0).epsilon(0.1));
  // Second order with a constant of order |ω|³ T: 1.84³ * 10 * dt² ~ 62 dt².
  CHECK(e3 <= 62 * 0.005 * 0.005);
}

TEST_CASE("explicit Euler is first order on the symmetric top", "[rotation][order]") {
  const double e1 = symmetric_top_error<ExplicitEuler>(0.004);
  const double e2 = symmetric_top_error<ExplicitEuler>(0.002);
  INFO("errors " << e1 << " " << e2);
  CHECK(e1 / e2 == Approx(2.0).epsilon(0.1));
}

TEST_CASE(
    "extreme inertia ratios 1e-3 and 1e-6 (a needle): the implicit leapfrog follows the "
    "exact top",
    "[rotation][hard]") {
  // A needle along body z: I = (1, 1, r). The exact solution is the symmetric top's; a scheme
  // that treats I_z as zero or divides its errors by I_z shows up at once. |ω| dt = 0.009.
  for (double r : {1e-3, 1e-6}) {
    const Eigen::Vector3d w0(0.3, 0.5, 0.7);
    const double err = symmetric_top_error<ImplicitQuaternionLeapfrog>(0.01, 1.0, r, w0);
    INFO("ratio " << r << " error " << err);
    // Same constant as for the symmetric top: |ω|³ T dt² with |ω| = 0.91.
    CHECK(err <= std::pow(w0.norm(), 3) * 10 * 0.01 * 0.01);
  }
}

TEMPLATE_TEST_CASE(
    "extreme inertia ratios: NO_SQUISH and Fincham are second order in the rate "
    "of their fastest rotor, and refuse a step it cannot take",
    "[rotation][hard]", NoSquish, FinchamLeapfrog) {
  // Both divide body angular momentum by each moment; for the needle I = (1, 1, r) the free
  // rotor about z runs at up to sqrt(2E / I_z) (18 rad/s for r = 1e-3, 580 for 1e-6) although
  // |ω| = 0.91, and their error constant is set by that rate: the needle needs small steps.
  const Eigen::Vector3d w0(0.3, 0.5, 0.7);
  RigidBodyRun<TestType> refused(TestType{}, 0.01);
  refused.add_body({1.0, 1.0, 1e-6}, w0);
  CHECK_THROWS_AS(refused.initialize(), UnsafeTimeStep);

  const double r = 1e-3;
  const double e2 = w0.dot(Eigen::Vector3d(1.0, 1.0, r).cwiseProduct(w0));
  const double rate = std::sqrt(e2 / r);
  const double dt = 1.0 / std::ceil(20.0 * rate);  // rate * dt ~ 0.05, and 10 / dt steps exactly
  const double err1 = symmetric_top_error<TestType>(dt, 1.0, r, w0);
  const double err2 = symmetric_top_error<TestType>(dt / 2, 1.0, r, w0);
  INFO("rate " << rate << " dt " << dt << " errors " << err1 << " " << err2);
  if constexpr (std::is_same_v<TestType, NoSquish>) {
    CHECK(err1 / err2 == Approx(4.0).epsilon(0.15));
  } else {
    // Measured 5.5 at rate dt = 0.05: Fincham is still pre-asymptotic here, and at least
    // second order.
    CHECK(err1 / err2 >= 3.6);
  }
  // Second order in the rotor rate: phase error ~ T |ω| (rate dt)².
  CHECK(err1 <= 10.0 * w0.norm() * std::pow(rate * dt, 2));
}

TEMPLATE_TEST_CASE("SI micro-grain inertia gives the same dimensionless trajectory",
                   "[rotation][hard]", GRAINS_ALL_SCHEMES) {
  // I ~ 1e-30 kg m^2, ω ~ 1e4 rad/s, dipole torque scaled as I ω²: time scales by 1e-4.
  auto trajectory = [](double inertia_scale, double rate) {
    DipoleInField dip;
    dip.moment_body = Eigen::Vector3d(0.3, -0.2, 1.0) * inertia_scale * rate * rate;
    dip.field = Eigen::Vector3d(0.0, 0.5, 1.0);
    RigidBodyRun<TestType> run(TestType{}, 0.005 / rate, dip);
    run.add_body(Eigen::Vector3d(1.0, 2.0, 3.0) * inertia_scale,
                 Eigen::Vector3d(1.0, 0.5, 0.3) * rate, grains_test::generic_orientation());
    run.run(2000);
    return std::pair{run.orientation(0), Eigen::Vector3d(run.omega_body(0) / rate)};
  };
  const auto [q_unit, w_unit] = trajectory(1.0, 1.0);
  const auto [q_si, w_si] = trajectory(1e-30, 1e4);
  CHECK(angle_between(q_unit, q_si) <= 1e-11);
  CHECK((w_unit - w_si).norm() <= 1e-11 * w_unit.norm());
}

TEMPLATE_TEST_CASE("fast spin, |omega| dt = 0.5, stays bounded and converges", "[rotation][hard]",
                   ImplicitQuaternionLeapfrog, NoSquish) {
  // Free asymmetric top near its stable axis; 2000 steps = 1000 rad of rotation.
  const Eigen::Vector3d I(1.0, 2.0, 3.0), w0(0.1, 0.2, 1.0);
  const double dt = 0.5 / w0.norm();
  RigidBodyRun<TestType> run(TestType{}, dt);
  run.add_body(I, w0, grains_test::generic_orientation());
  run.initialize();
  const double e0 = run.energy(0);
  const Eigen::Vector3d L0 = run.angular_momentum_world(0);
  double worst_e = 0.0;
  for (int n = 0; n < 2000; ++n) {
    run.step();
    REQUIRE(run.last_report().not_converged == 0);
    worst_e = std::max(worst_e, std::abs(run.energy(0) - e0) / e0);
  }
  INFO("energy error " << worst_e);
  // A second-order scheme's energy error is O((|ω|Δt)²) = 0.25 times an O(1) factor of the
  // anisotropy; a blow-up or drift would exceed it.
  CHECK(worst_e <= 0.1);
  // |L| is an invariant (exactly for NO_SQUISH).
  CHECK(std::abs(run.angular_momentum_world(0).norm() - L0.norm()) <= 0.1 * L0.norm());
}

TEST_CASE("the implicit leapfrog converges at |omega| dt = 0.5 within a few iterations",
          "[rotation][hard]") {
  RigidBodyRun<ImplicitQuaternionLeapfrog> run(ImplicitQuaternionLeapfrog{}, 0.5);
  run.add_body({1.0, 2.0, 3.0}, {0.6, 0.5, 0.5}, grains_test::generic_orientation());
  run.run(100);
  // Contraction factor ½ Δt |∂ω̇/∂ω| ≈ 0.25 * 0.9: 1e-12 needs about 20 iterations at most.
  CHECK(run.last_report().not_converged == 0);
  CHECK(run.last_report().max_iterations <= 20);
  CHECK(run.last_report().mean_iterations >= 3.0);
}

TEMPLATE_TEST_CASE("a time step beyond the scheme's |omega| dt bound is refused", "[rotation]",
                   GRAINS_ALL_SCHEMES) {
  RigidBodyRun<TestType> run(TestType{}, 2.0);
  run.add_body({1.0, 2.0, 3.0}, {0.0, 0.0, 1.0});
  CHECK_THROWS_AS(run.initialize(), UnsafeTimeStep);
  CHECK_THROWS_WITH(run.initialize(), grains_test::contains("rotation"));
}

TEMPLATE_TEST_CASE("Fincham and explicit Euler refuse the fast-spin step", "[rotation][hard]",
                   FinchamLeapfrog, ExplicitEuler) {
  // Measured: Fincham's energy error reaches O(1) at |ω| dt = 0.5 on this body.
  const Eigen::Vector3d w0(0.1, 0.2, 1.0);
  RigidBodyRun<TestType> run(TestType{}, 0.5 / w0.norm());
  run.add_body({1.0, 2.0, 3.0}, w0);
  CHECK_THROWS_AS(run.initialize(), UnsafeTimeStep);
}

TEST_CASE("bad options are refused before any work", "[rotation]") {
  RigidBodyRun<ImplicitQuaternionLeapfrog> run(ImplicitQuaternionLeapfrog{.tolerance = 0.0}, 0.01);
  run.add_body({1.0, 2.0, 3.0}, {0.0, 0.0, 1.0});
  CHECK_THROWS_WITH(run.initialize(), grains_test::contains("tolerance"));
  CHECK_THROWS_WITH(ImplicitQuaternionLeapfrog{.max_iterations = 0}.validate(),
                    grains_test::contains("max_iterations"));
  CHECK_THROWS_WITH(NoSquish{.rotor_substeps = 0}.validate(),
                    grains_test::contains("rotor_substeps"));
  CHECK_THROWS_AS(RigidBodyRun<NoSquish>(NoSquish{}, -1.0), std::invalid_argument);
  RigidBodyRun<NoSquish> r2(NoSquish{}, 0.01);
  CHECK_THROWS_WITH(r2.add_body({1.0, -2.0, 3.0}, {0, 0, 1}), grains_test::contains("moments"));
}

TEST_CASE("fixed-count mode reports bodies that did not reach the tolerance", "[rotation]") {
  ImplicitQuaternionLeapfrog s{
      .tolerance = 1e-14, .mode = IterationMode::fixed, .fixed_iterations = 1};
  RigidBodyRun<ImplicitQuaternionLeapfrog> run(s, 0.05);
  run.add_body({1.0, 2.0, 3.0}, {1.0, 0.5, 0.3});
  run.add_body({1.0, 2.0, 3.0}, Eigen::Vector3d::Zero());
  run.step();
  // One iteration cannot reach 1e-14 for the spinning body; the body at rest is converged.
  CHECK(run.last_report().not_converged == 1);
  CHECK(run.last_report().mean_iterations == 1.0);
  ImplicitQuaternionLeapfrog capped{.tolerance = 1e-14, .max_iterations = 2};
  RigidBodyRun<ImplicitQuaternionLeapfrog> run2(capped, 0.05);
  run2.add_body({1.0, 2.0, 3.0}, {1.0, 0.5, 0.3});
  run2.step();
  CHECK(run2.last_report().not_converged == 1);
  CHECK(run2.last_report().max_iterations == 2);
}

TEST_CASE("fixed-count mode flags a body exactly when tolerance mode would iterate on",
          "[rotation]") {
  // One step from the same state: tolerance mode stops after K iterations, so its test failed
  // after K - 1; a fixed count of K - 1 must report the body, a fixed count of K must not.
  for (const double wdt : {0.01, 0.1, 0.4}) {
    const Eigen::Vector3d I(1.0, 2.0, 3.0), w0 = Eigen::Vector3d(1.0, 0.5, 0.3).normalized();
    RigidBodyRun<ImplicitQuaternionLeapfrog> tol(ImplicitQuaternionLeapfrog{.max_iterations = 50},
                                                 wdt);
    tol.add_body(I, w0, grains_test::generic_orientation());
    tol.step();
    const std::size_t K = tol.last_report().max_iterations;
    INFO("|omega| dt = " << wdt << ": tolerance mode took " << K << " iterations");
    REQUIRE(tol.last_report().not_converged == 0);
    REQUIRE(K >= 3);
    for (const std::size_t count : {K - 1, K}) {
      RigidBodyRun<ImplicitQuaternionLeapfrog> fixed(
          ImplicitQuaternionLeapfrog{.mode = IterationMode::fixed, .fixed_iterations = count}, wdt);
      fixed.add_body(I, w0, grains_test::generic_orientation());
      fixed.step();
      CHECK(fixed.last_report().not_converged == (count < K ? 1u : 0u));
    }
  }
}

TEST_CASE("the implicit leapfrog gives each body of a batch its single-body result", "[rotation]") {
  // 37 bodies cross the 32-body blocks of the iteration; every body must come out as if alone,
  // up to the tolerance: a block iterates until its slowest body converges, so a body may take
  // extra iterations that move ω by less than tolerance |ω| per step.
  DipoleInField dip{{0.2, 0.0, 1.0}, {0.0, 0.3, 1.0}};
  RigidBodyRun<ImplicitQuaternionLeapfrog> batch(ImplicitQuaternionLeapfrog{}, 0.01, dip);
  std::vector<Eigen::Vector3d> w0;
  for (int i = 0; i < 37; ++i) {
    w0.emplace_back(std::sin(i + 1.0), std::cos(2.0 * i), 0.1 * i - 1.0);
    batch.add_body({1.0 + 0.01 * i, 2.0, 3.0}, w0.back(), grains_test::generic_orientation());
  }
  batch.run(50);
  for (int i : {0, 31, 32, 36}) {
    RigidBodyRun<ImplicitQuaternionLeapfrog> one(ImplicitQuaternionLeapfrog{}, 0.01, dip);
    one.add_body({1.0 + 0.01 * i, 2.0, 3.0}, w0[i], grains_test::generic_orientation());
    one.run(50);
    const double bound = 50 * 10 * ImplicitQuaternionLeapfrog{}.tolerance;
    CHECK(angle_between(one.orientation(0), batch.orientation(i)) <= bound);
    CHECK((one.omega_body(0) - batch.omega_body(i)).norm() <= bound * w0[i].norm());
  }
}

}  // namespace file_test_rotation_schemes
