// collision: one binary collision of two primary spheres with the Hertz-Mindlin law of grains,
// measured (contact duration, restitution, overlap, energy balance) and checked for time-step
// safety. Run `collision --help` for the flags.
//
// Exit codes: 0 done; 1 a failed run; 2 bad input (one line on stderr); 3 the given --dt is unsafe
// for the physics (limiting term, its value and a safe step on stderr), or the impact lies beyond
// the contact model (Hertz's small-strain limit: the predicted overlap and the limit on stderr; or
// a result that came out not a number, named).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/drivers/collision.hpp>
#include <grains/io/safe_output.hpp>
#include <iostream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

#include "../common/command_line.hpp"
#include "../common/json.hpp"

namespace {

using grains::tools::json_number;
using grains::tools::json_string;

constexpr const char* program = "collision";

constexpr const char* description =
    R"(collision: one collision of two primary spheres of one material (grains::HertzMindlin: Hertz
normal force, Eq. 5 or restitution damping, Mindlin-Deresiewicz friction), in their centre-of-mass
frame. SI units; --flag value or --flag=value.)";

constexpr const char* footer =
    R"(Prints the contact duration (and the elastic Hertz value 2.868 (m*^2/(R* E*^2 v))^(1/5)), normal
and tangential restitution (tangential: of the contact-point velocity; none for head-on impacts),
the largest overlap, the energy balance, and the time-step verdict.
Exit codes: 0 done, 1 a failed run, 2 bad input, 3 --dt unsafe for the given physics, or an impact beyond the
contact model (predicted overlap above HertzMindlin::max_overlap_ratio = 0.1 R*, or a result that is not a
number).)";

/// The command line, read into the law and the set-up; an exit code when the tool stops here.
std::optional<int> parse(int argc, char** argv, grains::HertzMindlin& law,
                         grains::contact::CollisionSetup& setup, bool& json,
                         std::optional<std::string>& trace) {
  using namespace grains_tools;
  CommandLine cli(program, description, footer);
  cli.number("--radius1", setup.radius1, "radius of sphere 1 [m] (default 1e-7)");
  cli.number("--radius2", setup.radius2, "radius of sphere 2 [m] (default 1e-7)");
  cli.number("--density", setup.density, "density of both spheres [kg/m^3] (default 1672.91)");
  cli.number("--young", law.young_modulus, "Young's modulus [Pa] (default 1e8)");
  cli.number("--poisson", law.poisson_ratio, "Poisson's ratio, in (-1, 0.5) (default 0.3)");
  cli.number("--friction", law.friction,
             "friction coefficient (gamma_t of Eq. 7), >= 0 (default 0.3)");
  auto* gamma_n = cli.number("--gamma-n", law.gamma_n,
                             "normal damping time of Eq. 5 [s], >= 0; this or --restitution");
  auto* restitution = cli.number("--restitution", law.restitution,
                                 "restitution coefficient in (0, 1]; this or --gamma-n");
  gamma_n->excludes(restitution);
  cli.number("--speed", setup.speed, "relative approach speed [m/s] (default 0.02)");
  cli.number(
      "--angle", [&setup](double deg) { setup.angle = deg * M_PI / 180.0; },
      "angle between approach and line of centres [deg], 0 = head-on (default 0)",
      Bound{[](double deg) { return deg >= 0.0 && deg < 90.0; }, "in [0, 90) degrees"});
  // Below 1: an overlap of R* or more lets a centre reach the other sphere (R* <= the smaller
  // radius) or a wall (R* = the radius); the centres then pass (docs/contacts.md).
  cli.number("--max-overlap-ratio", law.max_overlap_ratio,
             "largest predicted overlap / R* accepted, in (0, 1) (Hertz is a small-strain law; "
             "default 0.1: raise "
             "it to model a harder impact knowingly)",
             Bound{[](double x) { return x > 0.0 && x < 1.0; },
                   "in (0, 1): an overlap of R* or more lets a sphere's centre reach the other "
                   "sphere or a wall, "
                   "where no contact law holds"});
  cli.number("--dt", setup.dt,
             "time step [s]; default: the largest step every limit allows (contact duration / 30, "
             "Rayleigh "
             "time / 2, damping 2 m*/c), printed");
  cli.flag("--stiff-damping", law.stiff_damping,
           "with --gamma-n: its damping integrated implicitly (stable for any gamma_n; "
           "docs/contacts.md)");
  bool unclamped = false;
  cli.flag(
      "--unclamped", unclamped,
      "with --gamma-n: Eq. 5 as printed, the normal force not clamped at 0 (the damping may pull)");
  cli.number(
      "--end-time", setup.end_time,
      "run to this time [s] instead of stopping when the spheres separate (an over-damped contact "
      "creeps apart for ever)");
  cli.text("--trace", trace,
           "write CSV t,overlap,vn,fn every 100 steps to this file (vn: approach speed over the "
           "step from the "
           "positions [m/s], fn: normal force [N])",
           "FILE");
  cli.flag("--json", json, "print one JSON object instead of text");
  if (auto rc = cli.parse(argc, argv)) return rc;
  law.clamp_normal_force = !unclamped;
  if (trace) {
    if (trace->empty()) throw std::invalid_argument("--trace needs a file name");
    // Refused before any work: a folder (or a link to one); a device or FIFO is written in place,
    // a link's target replaced (grains::io::write_atomically).
    grains::io::OutputTarget target;
    try {
      target = grains::io::output_target(*trace);
    } catch (const std::exception& e) {
      throw std::invalid_argument("--trace: " + std::string(e.what()));
    }
    const std::filesystem::path dir = std::filesystem::absolute(target.path).parent_path();
    if (!target.in_place && !std::filesystem::is_directory(dir))
      throw std::invalid_argument("--trace " + *trace + ": the folder " + dir.string() +
                                  " does not exist; give a file in an existing folder");
  }
  if (!law.gamma_n && !law.restitution)
    throw std::invalid_argument(
        "give the damping: --gamma-n S (Eq. 5) or --restitution E (1 = elastic)");
  return std::nullopt;
}

}  // namespace

static int run_main(int argc, char** argv) {
  grains::HertzMindlin law{.young_modulus = 1e8, .poisson_ratio = 0.3, .friction = 0.3};
  grains::contact::CollisionSetup setup{
      .radius1 = 1e-7, .radius2 = 1e-7, .density = 1672.91, .speed = 0.02};
  bool json = false;
  std::optional<std::string> trace_file;
  std::ostringstream trace;
  try {
    if (auto rc = parse(argc, argv, law, setup, json, trace_file)) return *rc;
    if (trace_file) {
      trace.precision(17);
      trace << "t,overlap,vn,fn\n";
      setup.trace = [&trace](double t, double d, double vn, double fn) {
        trace << t << "," << d << "," << vn << "," << fn << "\n";
      };
    }
    law.validate();
    grains::contact::validate(setup);
  } catch (const std::exception& e) {
    std::cerr << "collision: " << e.what() << "\n";
    return 2;
  }

  grains::contact::CollisionResult r;
  try {
    r = grains::contact::simulate_collision(law, setup);
  } catch (const grains::UnsafeTimeStep& e) {
    std::cerr << "collision: " << e.what() << "\n";
    return 3;
  } catch (const grains::ImpactBeyondModel& e) {
    std::cerr << "collision: " << e.what() << "\n";
    return 3;
  } catch (const std::invalid_argument& e) {
    std::cerr << "collision: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {  // a failed run (e.g. grains::NonFiniteState)
    std::cerr << "collision: error: " << e.what() << "\n";
    return 1;
  }
  if (trace_file) {
    try {
      grains::io::write_atomically(*trace_file, trace.str());
    } catch (const std::exception& e) {
      std::cerr << "collision: error: writing the trace: " << e.what() << "\n";
      return 1;
    }
  }

  const double safe_dt = r.limit.max_dt;
  if (json) {
    std::ostringstream o;
    o << "{\"contact_duration\": " << json_number(r.contact_duration)
      << ", \"hertz_duration\": " << json_number(r.hertz_duration)
      << ", \"restitution_normal\": " << json_number(r.restitution_normal)
      << ", \"restitution_tangential\": " << json_number(r.restitution_tangential)
      << ", \"max_overlap\": " << json_number(r.max_overlap)
      << ", \"energy_error\": " << json_number(r.energy_error)
      << ", \"kinetic_before\": " << json_number(r.kinetic_before)
      << ", \"kinetic_after\": " << json_number(r.kinetic_after)
      << ", \"dissipated_damping\": " << json_number(r.dissipated_damping)
      << ", \"dissipated_friction\": " << json_number(r.dissipated_friction)
      << ", \"dt\": " << json_number(r.dt)
      << ", \"dt_chosen\": " << (r.dt_chosen ? "true" : "false")
      << ", \"safe_dt\": " << json_number(safe_dt)
      << ", \"limiting_term\": " << json_string(r.limit.term)
      << ", \"limiting_detail\": " << json_string(r.limit.detail)
      << ", \"separated\": " << (r.separated ? "true" : "false") << ", \"steps\": " << r.steps
      << "}";
    std::cout << o.str() << "\n";
    return 0;
  }
  std::printf("collision of two primary spheres: R1 = %g m, R2 = %g m, rho = %g kg/m^3\n",
              setup.radius1, setup.radius2, setup.density);
  if (law.gamma_n)
    std::printf("material: Y = %g Pa, nu = %g, mu = %g, gamma_n = %g s (Eq. 5%s)\n",
                law.young_modulus, law.poisson_ratio, law.friction, *law.gamma_n,
                std::string(law.stiff_damping ? ", implicit" : "")
                    .append(law.clamp_normal_force ? "" : ", unclamped")
                    .c_str());
  else
    std::printf("material: Y = %g Pa, nu = %g, mu = %g, e = %g (Tsuji damping, alpha = %.6g)\n",
                law.young_modulus, law.poisson_ratio, law.friction, *law.restitution,
                law.tsuji_alpha());
  std::printf("impact: v = %g m/s at %g deg\n", setup.speed, setup.angle * 180.0 / M_PI);
  std::printf("time step: dt = %.4g s (%s)\n", r.dt,
              r.dt_chosen ? "chosen: the largest safe step" : "given");
  std::printf(
      "contact duration: %.5g s%s (elastic Hertz 2.868 (m*^2/(R* E*^2 v))^(1/5) = %.5g s), %zu "
      "steps in all\n",
      r.contact_duration, r.separated ? "" : " (still touching when stopped)", r.hertz_duration,
      r.steps);
  std::printf("restitution: normal %.5f, tangential ", r.restitution_normal);
  if (std::isfinite(r.restitution_tangential))
    std::printf("%.5f\n", r.restitution_tangential);
  else
    std::printf("none (head-on)\n");
  std::printf("max overlap: %.5g m (%.3g of R*)\n", r.max_overlap,
              r.max_overlap * (setup.radius1 + setup.radius2) / (setup.radius1 * setup.radius2));
  std::printf(
      "energy: kinetic before %.6g J, after %.6g J; dissipated by damping %.6g J, by friction %.6g "
      "J; "
      "balance error %.3g of the impact energy\n",
      r.kinetic_before, r.kinetic_after, r.dissipated_damping, r.dissipated_friction,
      r.energy_error);
  std::printf("time-step verdict: safe, dt = %.4g s <= %.4g s allowed by %s (%s)\n", r.dt, safe_dt,
              r.limit.term.c_str(), r.limit.detail.c_str());
  return 0;
}

int main(int argc, char** argv) {
  return grains::io::checked_exit("collision", run_main(argc, argv));
}
