// rotation_trajectory: integrates one free or dipole-torqued rigid body with any grains rotation
// scheme and prints its trajectory as CSV (t,q0,q1,q2,q3,wx,wy,wz,energy) on stdout.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <grains/core/time_step_limit.hpp>
#include <grains/io/safe_output.hpp>
#include <grains/rotation/explicit_euler.hpp>
#include <grains/rotation/fincham_leapfrog.hpp>
#include <grains/rotation/implicit_quaternion_leapfrog.hpp>
#include <grains/rotation/no_squish.hpp>
#include <grains/rotation/rigid_body_run.hpp>

namespace {

const char* const kUsage =
    "usage: rotation_trajectory --scheme NAME --inertia I1,I2,I3 --omega w1,w2,w3 --dt S\n"
    "                           --steps N --every K [--q0 w,x,y,z]\n"
    "                           [--dipole mx,my,mz --field Bx,By,Bz]\n"
    "  --scheme   iqa (the paper's implicit quaternion leapfrog, iterated to 1e-12),\n"
    "             iqa3 (the same, fixed 3 iterations), nosquish, fincham, euler\n"
    "  --inertia  principal moments [kg m^2], all > 0\n"
    "  --omega    initial angular velocity, body frame [rad/s]\n"
    "  --dt       time step [s] > 0;  --steps N >= 0;  --every K >= 1 (a row every K steps)\n"
    "  --q0       initial orientation body -> world, scalar first (default 1,0,0,0)\n"
    "  --dipole   body-fixed dipole [A m^2] and --field uniform field [T]: torque (R mu) x B\n"
    "output: t,q0,q1,q2,q3,wx,wy,wz,energy  (omega body frame, energy = kinetic + potential [J])\n";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::vector<double> parse_list(const std::string& flag, const std::string& text, std::size_t n) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(x))
      throw UsageError(flag + ": '" + item + "' is not a finite number");
    v.push_back(x);
  }
  if (v.size() != n)
    throw UsageError(flag + ": expected " + std::to_string(n) + " comma-separated numbers, got '" +
                     text + "'");
  return v;
}

long long parse_int(const std::string& flag, const std::string& text, long long min) {
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || end != text.c_str() + text.size())
    throw UsageError(flag + ": '" + text + "' is not an integer");
  if (errno == ERANGE)
    throw UsageError(flag + ": " + text + " is out of range (at most " +
                     std::to_string(std::numeric_limits<long long>::max()) + ")");
  if (x < min) throw UsageError(flag + ": must be >= " + std::to_string(min) + ", got " + text);
  return x;
}

struct Options {
  std::string scheme;
  Eigen::Vector3d inertia, omega;
  Eigen::Quaterniond q0 = Eigen::Quaterniond::Identity();
  double dt = 0.0;
  long long steps = -1, every = -1;
  grains::DipoleInField dipole;
};

Options parse(int argc, char** argv) {
  Options o;
  bool have_inertia = false, have_omega = false, have_dipole = false, have_field = false;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      std::cout << kUsage;
      std::exit(0);
    }
    if (i + 1 >= argc) throw UsageError(flag + ": missing value");
    const std::string value = argv[++i];
    if (flag == "--scheme") {
      o.scheme = value;
    } else if (flag == "--inertia") {
      const auto v = parse_list(flag, value, 3);
      o.inertia = {v[0], v[1], v[2]};
      if (!(o.inertia.minCoeff() > 0.0))
        throw UsageError("--inertia: principal moments must be positive, got '" + value + "'");
      have_inertia = true;
    } else if (flag == "--omega") {
      const auto v = parse_list(flag, value, 3);
      o.omega = {v[0], v[1], v[2]};
      have_omega = true;
    } else if (flag == "--q0") {
      const auto v = parse_list(flag, value, 4);
      o.q0 = Eigen::Quaterniond(v[0], v[1], v[2], v[3]);
      if (o.q0.norm() == 0.0) throw UsageError("--q0: the zero quaternion is not an orientation");
      // Refused, not normalised: a typo should not become another orientation silently.
      if (!(std::abs(o.q0.norm() - 1.0) <= 1e-9))
        throw UsageError("--q0: must be a unit quaternion, |q| = " + grains::message_number(o.q0.norm(), 6) +
                         "; give it normalised");
    } else if (flag == "--dt") {
      o.dt = parse_list(flag, value, 1)[0];
      if (!(o.dt > 0.0)) throw UsageError("--dt: must be positive, got '" + value + "'");
    } else if (flag == "--steps") {
      o.steps = parse_int(flag, value, 0);
    } else if (flag == "--every") {
      o.every = parse_int(flag, value, 1);
    } else if (flag == "--dipole") {
      const auto v = parse_list(flag, value, 3);
      o.dipole.moment_body = {v[0], v[1], v[2]};
      have_dipole = true;
    } else if (flag == "--field") {
      const auto v = parse_list(flag, value, 3);
      o.dipole.field = {v[0], v[1], v[2]};
      have_field = true;
    } else {
      throw UsageError(flag + ": unknown flag");
    }
  }
  if (o.scheme.empty()) throw UsageError("--scheme: required");
  if (!have_inertia) throw UsageError("--inertia: required");
  if (!have_omega) throw UsageError("--omega: required");
  if (!(o.dt > 0.0)) throw UsageError("--dt: required");
  if (o.steps < 0) throw UsageError("--steps: required");
  if (o.steps > 1'000'000'000'000LL)
    throw UsageError("--steps: " + std::to_string(o.steps) + " steps would not finish (more than 1e12)");
  if (o.every < 1) throw UsageError("--every: required");
  if (have_dipole != have_field)
    throw UsageError(std::string(have_dipole ? "--field" : "--dipole") +
                     ": --dipole and --field go together");
  return o;
}

template <class Scheme>
int run(const Options& o, Scheme scheme) {
  grains::RigidBodyRun<Scheme> body(scheme, o.dt, o.dipole);
  body.add_body(o.inertia, o.omega, o.q0);
  try {
    body.initialize();
  } catch (const grains::UnsafeTimeStep& e) {
    throw UsageError(std::string("--dt: ") + e.what());
  }
  std::printf("t,q0,q1,q2,q3,wx,wy,wz,energy\n");
  auto row = [&] {
    const Eigen::Quaterniond q = body.orientation(0);
    const Eigen::Vector3d w = body.omega_body(0);
    std::printf("%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", body.time(), q.w(),
                q.x(), q.y(), q.z(), w.x(), w.y(), w.z(), body.energy(0));
  };
  row();
  long long failed = 0;
  for (long long n = 1; n <= o.steps; ++n) {
    body.step();
    if (body.last_report().not_converged != 0) {
      if (failed++ == 0)
        std::fprintf(stderr, "rotation_trajectory: step %lld: the fixed-point iteration did not "
                             "converge\n", n);
    }
    if (n % o.every == 0) row();
  }
  if (failed) {
    std::fprintf(stderr, "rotation_trajectory: the iteration did not converge in %lld of %lld steps; the "
                 "rows after the first such step are not the scheme's answer (exit 1)\n", failed, o.steps);
    return 1;
  }
  return 0;
}

}  // namespace

static int run_main(int argc, char** argv) {
  try {
    const Options o = parse(argc, argv);
    const std::map<std::string, std::function<int()>> schemes{
        {"iqa", [&] { return run(o, grains::ImplicitQuaternionLeapfrog{}); }},
        {"iqa3", [&] {
           return run(o, grains::ImplicitQuaternionLeapfrog{.mode = grains::IterationMode::fixed,
                                                            .fixed_iterations = 3});
         }},
        {"nosquish", [&] { return run(o, grains::NoSquish{}); }},
        {"fincham", [&] { return run(o, grains::FinchamLeapfrog{}); }},
        {"euler", [&] { return run(o, grains::ExplicitEuler{}); }},
    };
    const auto it = schemes.find(o.scheme);
    if (it == schemes.end())
      throw UsageError("--scheme: unknown scheme '" + o.scheme +
                       "' (known: iqa, iqa3, nosquish, fincham, euler)");
    return it->second();
  } catch (const UsageError& e) {
    std::cerr << "rotation_trajectory: " << e.what() << "\n  (run 'rotation_trajectory --help' for the flags)\n";
    return 2;
  }
}

int main(int argc, char** argv) { return grains::io::checked_exit("rotation_trajectory", run_main(argc, argv)); }
