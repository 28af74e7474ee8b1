// Rotation schemes against the exact asymmetric top (Jacobi elliptic functions), the Dzhanibekov
// flip, conservation over 1e5 steps and the long-run energy error with a conservative torque.
#include <cmath>
#include <vector>

#include "grains_test.hpp"
#include "rotation/exact_top.hpp"
#include "rotation/schemes.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_rotation_exact {

using namespace grains;
using grains_test::angle_between;

namespace {
// Hairer–Lubich–Wanner free rigid body: I = (2, 1, 2/3), m(0) = (cos 1.1, 0, sin 1.1).
const Eigen::Vector3d hlw_inertia(2.0, 1.0, 2.0 / 3.0);
const Eigen::Vector3d hlw_omega(std::cos(1.1) / 2.0, 0.0, std::sin(1.1) / (2.0 / 3.0));

template <class Scheme>
double asymmetric_top_error(double dt, double T, const Eigen::Vector3d& I,
                            const Eigen::Vector3d& w0) {
  const Eigen::Quaterniond q0 = grains_test::generic_orientation();
  const grains_test::AsymmetricTop exact(I, w0, q0);
  RigidBodyRun<Scheme> run(Scheme{}, dt);
  run.add_body(I, w0, q0);
  const auto steps = static_cast<std::size_t>(std::llround(T / dt));
  const std::size_t every = steps / 20;
  double worst = 0.0;
  for (std::size_t n = 1; n <= steps; ++n) {
    run.step();
    if (n % every == 0)
      worst = std::max(worst, angle_between(run.orientation(0), exact.orientation(run.time())));
  }
  return worst;
}
}  // namespace

TEMPLATE_TEST_CASE("asymmetric top (HLW): error against the exact solution falls fourfold",
                   "[rotation][exact][order]", ImplicitQuaternionLeapfrog, NoSquish,
                   FinchamLeapfrog) {
  // |ω| = 1.36 rad/s; dt = 0.02, 0.01 is |ω| dt = 0.027, 0.014 over t in [0, 100].
  const double e1 = asymmetric_top_error<TestType>(0.02, 100.0, hlw_inertia, hlw_omega);
  const double e2 = asymmetric_top_error<TestType>(0.01, 100.0, hlw_inertia, hlw_omega);
  INFO("errors " << e1 << " " << e2);
  CHECK(e1 / e2 == Approx(4.0).epsilon(0.1));
  // The phase error of a second-order scheme grows like |ω|³ T dt²: 2.5 * 100 * 1e-4.
  CHECK(e2 <= 2.5e-2);
}

TEMPLATE_TEST_CASE("asymmetric top with inertia ratio 1e-3 follows the exact solution",
                   "[rotation][exact][hard]", ImplicitQuaternionLeapfrog, grains_test::IqaFixed3) {
  // I = (1e-3, 1, 1.0005): a needle with a slightly flattened cross-section (I_x + I_y >= I_z).
  const Eigen::Vector3d I(1e-3, 1.0, 1.0005), w0(0.3, 0.5, 0.7);
  const double e1 = asymmetric_top_error<TestType>(0.02, 20.0, I, w0);
  const double e2 = asymmetric_top_error<TestType>(0.01, 20.0, I, w0);
  INFO("errors " << e1 << " " << e2);
  CHECK(e1 / e2 == Approx(4.0).epsilon(0.15));
  CHECK(e2 <= std::pow(w0.norm(), 3) * 20.0 * 1e-4);
}

namespace {
/// Times where ω_y changes sign, by linear interpolation between samples.
template <class F>
std::vector<double> sign_changes(F&& omega_y, double dt, double T) {
  std::vector<double> t;
  double prev = omega_y(0.0);
  for (double s = dt; s <= T; s += dt) {
    const double cur = omega_y(s);
    if ((prev < 0.0) != (cur < 0.0)) t.push_back(s - dt * cur / (cur - prev));
    prev = cur;
  }
  return t;
}
}  // namespace

TEMPLATE_TEST_CASE("Dzhanibekov flip: flip times match the exact solution",
                   "[rotation][exact][hard]", ImplicitQuaternionLeapfrog, NoSquish,
                   FinchamLeapfrog) {
  // I = (3, 5, 9), L_body(0) = (0, 2, 0.01): spin about the intermediate axis, which flips.
  const Eigen::Vector3d I(3.0, 5.0, 9.0), w0(0.0, 0.4, 0.00111);
  const grains_test::AsymmetricTop exact(I, w0, Eigen::Quaterniond::Identity());
  const double T = 250.0;
  const std::vector<double> want =
      sign_changes([&](double t) { return exact.omega(t).y(); }, 1e-3, T);
  REQUIRE(want.size() >= 4);
  auto flips = [&](double dt) {
    RigidBodyRun<TestType> run(TestType{}, dt);
    run.add_body(I, w0);
    std::vector<double> got;
    double prev = w0.y();
    while (run.time() < T) {
      run.step();
      const double cur = run.omega_body(0).y();
      if ((prev < 0.0) != (cur < 0.0)) got.push_back(run.time() - dt * cur / (cur - prev));
      prev = cur;
    }
    return got;
  };
  const std::vector<double> got = flips(0.01);
  const std::vector<double> got_half = flips(0.005);
  REQUIRE(got.size() == want.size());
  REQUIRE(got_half.size() == want.size());
  const double period = want[1] - want[0];
  for (std::size_t j = 0; j < want.size(); ++j) {
    INFO("flip " << j << " exact " << want[j] << " got " << got[j] << " / " << got_half[j]);
    // Near the separatrix the flip period is very sensitive to the invariants, so the bound is
    // relative to the period; halving dt must shrink the timing error (second order: ~4x).
    CHECK(std::abs(got[j] - want[j]) <= 0.01 * period);
    CHECK(std::abs(got_half[j] - want[j]) <= 0.4 * std::abs(got[j] - want[j]) + 1e-6 * period);
  }
}

TEMPLATE_TEST_CASE("torque-free: energy and world angular momentum over 1e5 steps",
                   "[rotation][conservation]", ImplicitQuaternionLeapfrog, NoSquish,
                   FinchamLeapfrog) {
  const Eigen::Vector3d I(1.0, 2.0, 3.0), w0(1.0, 0.5, 0.3);
  const double wdt = 0.01;
  const double dt = wdt / w0.norm();
  RigidBodyRun<TestType> run(TestType{}, dt);
  run.add_body(I, w0, grains_test::generic_orientation());
  run.initialize();
  const double e0 = run.energy(0);
  const Eigen::Vector3d L0 = run.angular_momentum_world(0);
  double e_early = 0.0, e_all = 0.0, l_all = 0.0;
  for (int n = 1; n <= 100000; ++n) {
    run.step();
    const double e = std::abs(run.energy(0) - e0) / e0;
    e_all = std::max(e_all, e);
    if (n <= 25000) e_early = e_all;
    l_all = std::max(l_all, (run.angular_momentum_world(0) - L0).norm() / L0.norm());
  }
  INFO("energy error first quarter " << e_early << ", whole run " << e_all << "; L error "
                                     << l_all);
  // Second order: the energy error is C (|ω| Δt)² with C of the order of the anisotropy (~0.1).
  CHECK(e_all <= 0.2 * wdt * wdt);
  if constexpr (std::is_same_v<TestType, FinchamLeapfrog>) {
    // Not symplectic: its energy error grows linearly, but L_world is exact (rounding only).
    CHECK(l_all <= 1e-10);
  } else if constexpr (std::is_same_v<TestType, NoSquish>) {
    // Symplectic: bounded energy error; each free-rotor flow keeps L_world exactly.
    CHECK(e_all <= 1.05 * e_early);
    CHECK(l_all <= 1e-12);
  } else {
    // Trapezoidal rule in the body frame: bounded energy error; L_world carries the bounded
    // O((|ω|Δt)²) error of the invariants and the attitude.
    CHECK(e_all <= 1.05 * e_early);
    CHECK(l_all <= 0.2 * wdt * wdt);
  }
}

namespace {
struct LongRun {
  double early = 0.0;  // max relative energy error over the first quarter
  double all = 0.0;    // over the whole run
  double norm_drift = 0.0;
};

template <class Scheme>
LongRun dipole_long_run(Scheme scheme, std::size_t steps) {
  // Dipole μ_b = (1, 0, 0) A m^2 in B = (0, 0, 1) T: a conservative, orientation-dependent
  // torque; I = (1, 2, 3), ω0 = (1, 0.5, 0.3), |ω0| Δt = 0.01.
  const Eigen::Vector3d I(1.0, 2.0, 3.0), w0(1.0, 0.5, 0.3);
  DipoleInField dip{{1.0, 0.0, 0.0}, {0.0, 0.0, 1.0}};
  RigidBodyRun<Scheme> run(scheme, 0.01 / w0.norm(), dip);
  run.add_body(I, w0);
  run.initialize();
  const double e0 = run.energy(0);
  const double scale = run.kinetic_energy(0) + dip.moment_body.norm() * dip.field.norm();
  LongRun r;
  for (std::size_t n = 1; n <= steps; ++n) {
    run.step();
    r.all = std::max(r.all, std::abs(run.energy(0) - e0) / scale);
    if (n <= steps / 4) r.early = r.all;
    r.norm_drift = std::max(r.norm_drift, std::abs(run.orientation(0).norm() - 1.0));
  }
  return r;
}
}  // namespace

TEST_CASE("default scheme: long-run energy error with a conservative torque stays below 1e-4",
          "[rotation][conservation][hard]") {
  const LongRun r = dipole_long_run(DefaultRotation{}, 200000);
  INFO("energy error first quarter " << r.early << ", whole run " << r.all);
  CHECK(r.all <= 1e-4);
  // Bounded, not growing with run length: over a run 4x longer a linear drift would give 4x,
  // a random walk 2x; a bounded error only samples a few more states of the same size.
  CHECK(r.all <= 1.5 * r.early);
  CHECK(r.norm_drift <= 1e-12);
}

TEST_CASE("norm treatments: renormalising q alone is the trap, the Cayley drift is not",
          "[rotation][conservation][hard]") {
  auto with = [](NormTreatment t) {
    ImplicitQuaternionLeapfrog s;
    s.norm = t;
    return dipole_long_run(s, 200000);
  };
  const LongRun cayley = with(NormTreatment::cayley_drift);
  const LongRun renormalize = with(NormTreatment::renormalize);
  const LongRun none = with(NormTreatment::none);
  INFO("cayley " << cayley.all << ", renormalize " << renormalize.all << " (early "
                 << renormalize.early << "), none " << none.all << " |q| drift "
                 << none.norm_drift);
  CHECK(cayley.all <= 1e-4);
  // The common practice: O(1) energy error after 2e5 steps, and still growing.
  CHECK(renormalize.all >= 0.1);
  CHECK(renormalize.all >= 1.5 * renormalize.early);
  // As printed, |q| drifts away from 1 and the energy error grows with it.
  CHECK(none.norm_drift >= 1e-3);
  CHECK(none.all >= 10 * cayley.all);
}

TEST_CASE("NO_SQUISH: long-run energy error with a conservative torque is bounded",
          "[rotation][conservation]") {
  const LongRun r = dipole_long_run(NoSquish{}, 200000);
  INFO("energy error first quarter " << r.early << ", whole run " << r.all);
  CHECK(r.all <= 1e-4);
  CHECK(r.all <= 1.5 * r.early);
}

}  // namespace file_test_rotation_exact
