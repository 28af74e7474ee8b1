// Rotation integrators over batches in the library's own storage (BodyArrays), and speed against
// error per scheme and time step, all in one run.
//
//   build-rotation/bench/bench_rotation --benchmark_counters_tabular=true
//   build-rotation/bench/bench_rotation --benchmark_filter=SpeedVsError
//       --benchmark_out=docs/speed-vs-error.csv --benchmark_out_format=csv   (one line)
//
// ns_per_body_step: one pre_force + one post_force per body (the forces between them are not
// part of the integrator and are held fixed). The errors of the SpeedVsError rows come from the
// single-body dipole problem below, integrated once per row outside the timed loop.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cmath>
#include <grains/drivers/rigid_body_run.hpp>
#include <grains/rotation/default.hpp>
#include <grains/rotation/explicit_euler.hpp>
#include <grains/rotation/fincham_leapfrog.hpp>
#include <grains/rotation/implicit_quaternion_leapfrog.hpp>
#include <grains/rotation/isotropic.hpp>
#include <grains/rotation/no_squish.hpp>
#include <grains/state/body_arrays.hpp>
#include <random>

using namespace grains;

namespace {

struct IqaFixed3 : ImplicitQuaternionLeapfrog {
  IqaFixed3() {
    mode = IterationMode::fixed;
    fixed_iterations = 3;
  }
};

// Test body of the error measurements: I = (1, 2, 3), ω0 = (1, 0.5, 0.3), dipole μ_b = (1, 0, 0)
// in B = (0, 0, 1), so the torque is O(I |ω|²).
const Eigen::Vector3d kInertia(1.0, 2.0, 3.0);
const Eigen::Vector3d kOmega(1.0, 0.5, 0.3);
const DipoleInField kDipole{{1.0, 0.0, 0.0}, {0.0, 0.0, 1.0}};

BodyArrays make_bodies(std::size_t n, double omega_norm, unsigned seed = 7) {
  BodyArrays b;
  b.resize(n);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(1.0, 3.0);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Quaterniond q = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized();
    const Eigen::Vector3d w = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized() * omega_norm;
    b.set_orientation(i, q);
    b.set_omega_body(i, w);
    b.ix[i] = u(rng);
    b.iy[i] = u(rng);
    b.iz[i] = b.ix[i] + b.iy[i] > 3.0 ? u(rng) : 0.5 * (b.ix[i] + b.iy[i]);
    b.mass[i] = 1.0;
    b.inv_mass[i] = 1.0;
    // Torque-free, so that |ω| Δt stays what it was set to however long the benchmark runs; the
    // schemes do the same arithmetic for any torque value.
    b.tx[i] = b.ty[i] = b.tz[i] = 0.0;
  }
  return b;
}

RotationBatch batch_of(BodyArrays& b) {
  return RotationBatch{b.size(),    b.q0.data(), b.q1.data(), b.q2.data(), b.q3.data(),
                       b.wx.data(), b.wy.data(), b.wz.data(), b.tx.data(), b.ty.data(),
                       b.tz.data(), b.ix.data(), b.iy.data(), b.iz.data()};
}

template <class Scheme>
void time_scheme(benchmark::State& state, std::size_t n, double omega_dt) {
  const double dt = 0.01;
  BodyArrays bodies = make_bodies(n, omega_dt / dt);
  const RotationBatch b = batch_of(bodies);
  Scheme scheme{};
  scheme.initialize(b, dt);
  double iterations = 0.0;
  std::size_t calls = 0;
  for (auto _ : state) {
    scheme.pre_force(b, dt);
    const RotationReport r = scheme.post_force(b, dt);
    iterations += r.mean_iterations;
    ++calls;
    benchmark::DoNotOptimize(bodies.q0.data());
    benchmark::ClobberMemory();
  }
  state.counters["ns_per_body_step"] =
      benchmark::Counter(static_cast<double>(n) * static_cast<double>(state.iterations()) * 1e-9,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["mean_iterations"] = calls ? iterations / static_cast<double>(calls) : 0.0;
  state.counters["bodies"] = static_cast<double>(n);
}

template <class Scheme>
void BM_Rotation(benchmark::State& state) {
  time_scheme<Scheme>(state, static_cast<std::size_t>(state.range(0)), 0.01);
}

// Naive array-of-structs version of the implicit leapfrog (Eigen types per body, the iteration
// to tolerance with an early exit per body): the "30x slower" reference of the issue.
void BM_RotationNaiveAoS(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  const double dt = 0.01;
  struct Body {
    Eigen::Quaterniond q, qdot_half;
    Eigen::Vector3d w, torque, inertia;
  };
  BodyArrays src = make_bodies(n, 1.0);
  std::vector<Body> bodies(n);
  for (std::size_t i = 0; i < n; ++i)
    bodies[i] = {src.orientation(i), Eigen::Quaterniond(0, 0, 0, 0), src.omega_body(i),
                 src.torque(i), src.principal_moments(i)};
  auto qmul = [](const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) { return a * b; };
  for (auto& body : bodies)
    body.qdot_half =
        Eigen::Quaterniond(0.5 * qmul(body.q, {0, body.w.x(), body.w.y(), body.w.z()}).coeffs());
  for (auto _ : state) {
    for (auto& body : bodies) {
      const Eigen::Quaterniond qn(body.q.coeffs() + dt * body.qdot_half.coeffs());
      body.q = qn.normalized();
    }
    for (auto& body : bodies) {
      const Eigen::Vector3d tb = body.q.conjugate() * body.torque;
      Eigen::Vector3d w = 2.0 * (body.q.conjugate() * body.qdot_half).vec();
      const Eigen::Vector3d wp = w;
      Eigen::Vector3d wd;
      for (int k = 0; k < 20; ++k) {
        wd = (tb - w.cross(body.inertia.cwiseProduct(w))).cwiseQuotient(body.inertia);
        const Eigen::Vector3d next = wp + 0.5 * dt * wd;
        const bool done = (next - w).norm() <= 1e-12 * next.norm();
        w = next;
        if (done) break;
      }
      const Eigen::Quaterniond qdd(
          0.5 * qmul(body.q, {-0.5 * w.squaredNorm(), wd.x(), wd.y(), wd.z()}).coeffs());
      body.qdot_half.coeffs() += dt * qdd.coeffs();
      body.w = w;
    }
    benchmark::DoNotOptimize(bodies.data());
    benchmark::ClobberMemory();
  }
  state.counters["ns_per_body_step"] =
      benchmark::Counter(static_cast<double>(n) * static_cast<double>(state.iterations()) * 1e-9,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["bodies"] = static_cast<double>(n);
}

// The Simulation's own isotropic path (grains/rotation/isotropic.hpp: kick in the world frame,
// exact turn by the constant world ω, body ω synchronised) over the same storage: what a scene
// of plain spheres pays instead of any rotation scheme.
void BM_RotationIsotropic(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  const double dt = 0.01;
  BodyArrays b = make_bodies(n, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    b.iy[i] = b.iz[i] = b.ix[i];
    b.set_omega_world(i, b.orientation(i) * b.omega_body(i));
  }
  for (auto _ : state) {
    grains::rot::isotropic_kick_drift(b, 0.5 * dt, dt);
    grains::rot::isotropic_kick_sync(b, 0.5 * dt);
    benchmark::DoNotOptimize(b.q0.data());
    benchmark::ClobberMemory();
  }
  state.counters["ns_per_body_step"] =
      benchmark::Counter(static_cast<double>(n) * static_cast<double>(state.iterations()) * 1e-9,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["bodies"] = static_cast<double>(n);
}

// Errors of the single-body dipole problem at |ω0| Δt = omega_dt.
struct Errors {
  double orientation = 0.0;  // geodesic angle at T = 20 against an RK4 reference [rad]
  double energy = 0.0;       // max |E − E0| / (K0 + |μ||B|) over 1e5 steps
};

Eigen::Quaterniond reference_orientation(double T) {
  // RK4 on (q, ω_b) at h = 1e-4: error ~ h⁴, far below every scheme's.
  Eigen::Vector4d q(1, 0, 0, 0);
  Eigen::Vector3d w = kOmega;
  auto rhs = [](const Eigen::Vector4d& qv, const Eigen::Vector3d& wv, Eigen::Vector4d& dq,
                Eigen::Vector3d& dw) {
    const Eigen::Quaterniond Q(qv[0], qv[1], qv[2], qv[3]);
    const Eigen::Quaterniond d = Q * Eigen::Quaterniond(0, wv.x(), wv.y(), wv.z());
    dq << 0.5 * d.w(), 0.5 * d.x(), 0.5 * d.y(), 0.5 * d.z();
    const Eigen::Quaterniond Qn = Q.normalized();
    const Eigen::Vector3d tw = (Qn * kDipole.moment_body).cross(kDipole.field);
    const Eigen::Vector3d tb = Qn.conjugate() * tw;
    dw = (tb - wv.cross(kInertia.cwiseProduct(wv))).cwiseQuotient(kInertia);
  };
  const double h = 1e-4;
  const long steps = std::lround(T / h);
  for (long i = 0; i < steps; ++i) {
    Eigen::Vector4d k1, k2, k3, k4;
    Eigen::Vector3d l1, l2, l3, l4;
    rhs(q, w, k1, l1);
    rhs(q + 0.5 * h * k1, w + 0.5 * h * l1, k2, l2);
    rhs(q + 0.5 * h * k2, w + 0.5 * h * l2, k3, l3);
    rhs(q + h * k3, w + h * l3, k4, l4);
    q += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    w += h / 6 * (l1 + 2 * l2 + 2 * l3 + l4);
  }
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
}

template <class Scheme>
Errors measure_errors(double omega_dt) {
  static const double T = 20.0;
  static const Eigen::Quaterniond ref = reference_orientation(T);
  const double dt0 = omega_dt / kOmega.norm();
  Errors e;
  {
    const auto steps = static_cast<std::size_t>(std::ceil(T / dt0));
    RigidBodyRun<Scheme> run(Scheme{}, T / static_cast<double>(steps), kDipole);
    run.add_body(kInertia, kOmega);
    run.run(steps);
    e.orientation = run.orientation(0).angularDistance(ref);
  }
  {
    RigidBodyRun<Scheme> run(Scheme{}, dt0, kDipole);
    run.add_body(kInertia, kOmega);
    run.initialize();
    const double e0 = run.energy(0);
    const double scale = run.kinetic_energy(0) + kDipole.moment_body.norm() * kDipole.field.norm();
    for (int n = 0; n < 100000; ++n) {
      run.step();
      e.energy = std::max(e.energy, std::abs(run.energy(0) - e0) / scale);
    }
  }
  return e;
}

constexpr double kOmegaDt[] = {0.0025, 0.005, 0.01, 0.02, 0.04, 0.08};

template <class Scheme>
void BM_SpeedVsError(benchmark::State& state) {
  const double omega_dt = kOmegaDt[state.range(0)];
  const Errors e = measure_errors<Scheme>(omega_dt);
  time_scheme<Scheme>(state, 10000, omega_dt);
  state.counters["omega_dt"] = omega_dt;
  state.counters["orientation_error"] = e.orientation;
  state.counters["energy_error"] = e.energy;
}

}  // namespace

BENCHMARK_TEMPLATE(BM_Rotation, ImplicitQuaternionLeapfrog)->Arg(1000)->Arg(10000)->Arg(1000000);
BENCHMARK_TEMPLATE(BM_Rotation, IqaFixed3)->Arg(1000)->Arg(10000)->Arg(1000000);
BENCHMARK_TEMPLATE(BM_Rotation, NoSquish)->Arg(1000)->Arg(10000)->Arg(1000000);
BENCHMARK_TEMPLATE(BM_Rotation, FinchamLeapfrog)->Arg(1000)->Arg(10000)->Arg(1000000);
BENCHMARK_TEMPLATE(BM_Rotation, ExplicitEuler)->Arg(1000)->Arg(10000)->Arg(1000000);
BENCHMARK(BM_RotationIsotropic)->Arg(1000)->Arg(10000)->Arg(1000000);
BENCHMARK(BM_RotationNaiveAoS)->Arg(1000)->Arg(10000);

BENCHMARK_TEMPLATE(BM_SpeedVsError, ImplicitQuaternionLeapfrog)->DenseRange(0, 5);
BENCHMARK_TEMPLATE(BM_SpeedVsError, IqaFixed3)->DenseRange(0, 5);
BENCHMARK_TEMPLATE(BM_SpeedVsError, NoSquish)->DenseRange(0, 5);
BENCHMARK_TEMPLATE(BM_SpeedVsError, FinchamLeapfrog)->DenseRange(0, 5);
BENCHMARK_TEMPLATE(BM_SpeedVsError, ExplicitEuler)->DenseRange(0, 5);

BENCHMARK_MAIN();
