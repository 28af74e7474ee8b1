// rotation_trajectory: integrates one free or dipole-torqued rigid body with any grains rotation
// scheme and prints its trajectory as CSV (t,q0,q1,q2,q3,wx,wy,wz,energy) on stdout.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <grains/core/time_step_limit.hpp>
#include <grains/drivers/rigid_body_run.hpp>
#include <grains/io/safe_output.hpp>
#include <grains/rotation/explicit_euler.hpp>
#include <grains/rotation/fincham_leapfrog.hpp>
#include <grains/rotation/implicit_quaternion_leapfrog.hpp>
#include <grains/rotation/no_squish.hpp>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "../common/command_line.hpp"

namespace {

constexpr const char* program = "rotation_trajectory";

constexpr const char* description =
    R"(rotation_trajectory: integrates one free or dipole-torqued rigid body with a grains rotation
scheme and prints its trajectory as CSV on stdout. SI units; --flag value or --flag=value.)";

constexpr const char* footer =
    R"(Output: t,q0,q1,q2,q3,wx,wy,wz,energy (omega in the body frame, energy = kinetic + potential [J]).
Exit codes: 0 done, 1 the iteration did not converge in some step, 2 bad input, 3 the state left double range
(a torque too large for the step).)";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Options {
  std::string scheme;
  Eigen::Vector3d inertia, omega;
  Eigen::Quaterniond q0 = Eigen::Quaterniond::Identity();
  double dt = 0.0;
  long long steps = -1, every = -1;
  grains::DipoleInField dipole;
};

/// The command line into o; an exit code when the tool stops here.
std::optional<int> parse(int argc, char** argv, Options& o) {
  using namespace grains_tools;
  CommandLine cli(program, description, footer);
  const auto vec3 = [](Eigen::Vector3d& v) {
    return [&v](const std::vector<double>& x) { v = {x[0], x[1], x[2]}; };
  };
  cli.text("--scheme", o.scheme,
           "iqa (the paper's implicit quaternion leapfrog, iterated to 1e-12), iqa3 (the same, "
           "fixed 3 "
           "iterations), nosquish, fincham, euler",
           "NAME")
      ->required();
  cli.numbers(
         "--inertia", 3,
         [&o](const std::vector<double>& x) {
           o.inertia = {x[0], x[1], x[2]};
           if (!(o.inertia.minCoeff() > 0.0))
             throw CLI::ValidationError("--inertia", "principal moments must be positive");
         },
         "principal moments [kg m^2], all > 0", "I1,I2,I3")
      ->required();
  cli.numbers("--omega", 3, vec3(o.omega), "initial angular velocity, body frame [rad/s]",
              "W1,W2,W3")
      ->required();
  cli.numbers(
      "--q0", 4,
      [&o](const std::vector<double>& x) {
        o.q0 = Eigen::Quaterniond(x[0], x[1], x[2], x[3]);
        if (o.q0.norm() == 0.0)
          throw CLI::ValidationError("--q0", "the zero quaternion is not an orientation");
        // Refused, not normalised: a typo should not become another orientation silently.
        if (!(std::abs(o.q0.norm() - 1.0) <= 1e-9))
          throw CLI::ValidationError("--q0", "must be a unit quaternion, |q| = " +
                                                 num(o.q0.norm()) + "; give it normalised");
      },
      "initial orientation body -> world, scalar first (default 1,0,0,0)", "W,X,Y,Z");
  cli.number("--dt", o.dt, "time step [s]", positive())->required();
  cli.integer("--steps", o.steps, "steps, at most 1e12", 0, 1'000'000'000'000LL)->required();
  cli.integer("--every", o.every, "a row every K steps", 1, std::numeric_limits<long long>::max())
      ->required();
  auto* dipole = cli.numbers("--dipole", 3, vec3(o.dipole.moment_body),
                             "body-fixed dipole [A m^2]; with --field", "MX,MY,MZ");
  auto* field = cli.numbers("--field", 3, vec3(o.dipole.field),
                            "uniform field [T]; with --dipole: torque (R mu) x B", "BX,BY,BZ");
  dipole->needs(field);
  field->needs(dipole);
  return cli.parse(argc, argv);
}

template <class Scheme>
int run(const Options& o, Scheme scheme) {
  grains::RigidBodyRun<Scheme> body(scheme, o.dt, o.dipole);
  body.add_body(o.inertia, o.omega, o.q0);
  try {
    body.initialize();
  } catch (const grains::BodyBeyondDouble& e) {  // the input at fault, not the step
    const bool omega = e.input() == grains::BodyBeyondDouble::Input::omega;
    throw UsageError(std::string(omega ? "--omega: " : "--inertia: ") + e.detail());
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
  // No row that is not a number: a state that leaves double range (a torque |mu| |B| too large
  // for the step) stops the run at its step, exit 3, with the state and the torque named.
  auto finite_state = [&](long long n) {
    const Eigen::Quaterniond q = body.orientation(0);
    const Eigen::Vector3d w = body.omega_body(0);
    if (q.coeffs().allFinite() && w.allFinite() && std::isfinite(body.energy(0))) return true;
    std::fprintf(
        stderr,
        "rotation_trajectory: error: step %lld (t = %.6g s): the state is not finite (q = "
        "%g,%g,%g,%g, "
        "omega = %g,%g,%g rad/s, energy %g J)%s; the run stopped there, its rows before are kept\n",
        n, body.time(), q.w(), q.x(), q.y(), q.z(), w.x(), w.y(), w.z(), body.energy(0),
        o.dipole.active()
            ? (", with the dipole torque up to |mu| |B| = " +
               grains::message_number(o.dipole.moment_body.norm() * o.dipole.field.norm(), 4) +
               " N m: give a smaller --dipole, --field or --dt")
                  .c_str()
            : "");
    return false;
  };
  if (!finite_state(0)) return 3;
  row();
  long long failed = 0;
  for (long long n = 1; n <= o.steps; ++n) {
    body.step();
    if (!finite_state(n)) return 3;
    if (body.last_report().not_converged != 0) {
      if (failed++ == 0)
        std::fprintf(stderr,
                     "rotation_trajectory: step %lld: the fixed-point iteration did not "
                     "converge\n",
                     n);
    }
    if (n % o.every == 0) row();
  }
  if (failed) {
    std::fprintf(stderr,
                 "rotation_trajectory: the iteration did not converge in %lld of %lld steps; the "
                 "rows after the first such step are not the scheme's answer (exit 1)\n",
                 failed, o.steps);
    return 1;
  }
  return 0;
}

}  // namespace

static int run_main(int argc, char** argv) {
  try {
    Options o;
    if (auto rc = parse(argc, argv, o)) return *rc;
    const std::map<std::string, std::function<int()>> schemes{
        {"iqa", [&] { return run(o, grains::ImplicitQuaternionLeapfrog{}); }},
        {"iqa3",
         [&] {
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
    std::cerr << "rotation_trajectory: " << e.what() << " (see --help)\n";
    return 2;
  }
}

int main(int argc, char** argv) {
  return grains::io::checked_exit("rotation_trajectory", run_main(argc, argv));
}
