// rolling_sphere: one sphere set rolling without slip on a floor under gravity, with a rolling
// resistance of grains (ContactModel's rolling slot: Ai et al. 2011 models A and C), measured
// against the rolling distance 7 v0^2 / (10 mu_r g). Run `rolling_sphere --help` for the flags.
//
// Exit codes: 0 done; 1 a failed run; 2 bad input (one line on stderr); 3 a time step the
// physics does not allow (the limiting term on stderr).
#include <cmath>
#include <cstdio>
#include <grains/drivers/rolling_sphere.hpp>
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

constexpr const char* program = "rolling_sphere";

constexpr const char* description =
    R"(rolling_sphere: one sphere rolling without slip on a floor (a plane wall) under gravity, with
a linear spring-dashpot contact (k_n, a damping ratio 0.3, Coulomb friction) and a rolling
resistance: none, constant torque (Ai et al. 2011 model A) or elastic-plastic spring-dashpot (model
C). SI units; --flag value or --flag=value.)";

constexpr const char* footer =
    R"(Prints the distance rolled against 7 v0^2 / (10 mu_r g), the stop time against
v0 / (5/7 mu_r g), and the energy balance (E_total - E_total(0)) / dissipated.
Exit codes: 0 done, 1 a failed run, 2 bad input, 3 a time step the physics does not allow.)";

std::optional<int> parse(int argc, char** argv, grains::contact::RollingSetup& s, bool& json) {
  using namespace grains_tools;
  CommandLine cli(program, description, footer);
  std::string model = "constant-torque";
  cli.text("--rolling-model", model,
           "none | constant-torque | spring-dashpot (default constant-torque)", "MODEL");
  cli.number("--rolling-friction", s.rolling_friction,
             "rolling friction coefficient mu_r, in (0, 1e6] (default 0.05)",
             Bound{[](double x) { return x > 0.0 && x <= 1e6; }, "in (0, 1e6]"});
  cli.number("--speed", s.speed, "initial speed v0 [m/s], rolling without slip (default 0.1)",
             Bound{[](double x) { return x > 0.0; }, "positive"});
  cli.number("--radius", s.radius, "sphere radius R [m] (default 1e-3)",
             Bound{[](double x) { return x > 0.0; }, "positive"});
  cli.number("--end-time", s.end_time,
             "run to this time [s] (default: until the sphere stops, and a tenth longer)",
             Bound{[](double x) { return x > 0.0; }, "positive"});
  cli.flag("--json", json, "print one JSON object instead of text");
  if (auto rc = cli.parse(argc, argv)) return rc;
  if (model == "none") {
    s.model = grains::contact::RollingModel::none;
    if (s.end_time == 0.0)
      throw std::invalid_argument(
          "--rolling-model none rolls for ever: give --end-time T to stop it");
  } else if (model == "constant-torque") {
    s.model = grains::contact::RollingModel::constant_torque;
  } else if (model == "spring-dashpot") {
    s.model = grains::contact::RollingModel::spring_dashpot;
  } else {
    throw std::invalid_argument("--rolling-model: '" + model +
                                "' is not a model; give none, constant-torque or spring-dashpot");
  }
  return std::nullopt;
}

}  // namespace

static int run_main(int argc, char** argv) {
  grains::contact::RollingSetup s;
  bool json = false;
  try {
    if (auto rc = parse(argc, argv, s, json)) return *rc;
    grains::contact::validate(s);
  } catch (const std::exception& e) {
    std::cerr << program << ": " << e.what() << "\n";
    return 2;
  }
  grains::contact::RollingResult r;
  try {
    r = grains::contact::simulate_rolling_sphere(s);
  } catch (const grains::UnsafeTimeStep& e) {
    std::cerr << program << ": " << e.what() << "\n";
    return 3;
  } catch (const std::invalid_argument& e) {
    std::cerr << program << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << program << ": error: " << e.what() << "\n";
    return 1;
  }
  const double predicted = 7.0 * s.speed * s.speed / (10.0 * s.rolling_friction * s.gravity);
  const double stop = s.speed / (5.0 / 7.0 * s.rolling_friction * s.gravity);
  const bool resisted = s.model != grains::contact::RollingModel::none;
  if (json) {
    std::ostringstream o;
    o << "{\"distance\": " << json_number(r.distance)
      << ", \"stop_time\": " << (r.stop_time < 0.0 ? "null" : json_number(r.stop_time))
      << ", \"energy_error\": " << json_number(r.energy_error)
      << ", \"gravity\": " << json_number(r.gravity)
      << ", \"predicted_distance\": " << json_number(resisted ? predicted : NAN)
      << ", \"predicted_stop_time\": " << json_number(resisted ? stop : NAN)
      << ", \"dissipated\": " << json_number(r.dissipated) << ", \"dt\": " << json_number(r.dt)
      << ", \"steps\": " << r.steps << "}";
    std::cout << o.str() << "\n";
    return 0;
  }
  std::printf("sphere: R = %g m, rho = %g kg/m^3, v0 = %g m/s rolling without slip, g = %g m/s^2\n",
              s.radius, s.density, s.speed, s.gravity);
  std::printf("rolling resistance: %s, mu_r = %g\n",
              s.model == grains::contact::RollingModel::none ? "none"
              : s.model == grains::contact::RollingModel::constant_torque
                  ? "constant torque (Ai et al. 2011 model A)"
                  : "spring-dashpot (Ai et al. 2011 model C)",
              s.rolling_friction);
  std::printf("time step: dt = %.4g s (limited by %s), %zu steps\n", r.dt, r.limit.term.c_str(),
              r.steps);
  if (resisted)
    std::printf("distance: %.6g m (7 v0^2 / (10 mu_r g) = %.6g m, ratio %.6f)\n", r.distance,
                predicted, r.distance / predicted);
  else
    std::printf("distance: %.6g m\n", r.distance);
  if (r.stop_time >= 0.0)
    std::printf("stopped at t = %.6g s (v0 / (5/7 mu_r g) = %.6g s)\n", r.stop_time, stop);
  else
    std::printf("still rolling at the end\n");
  std::printf("energy: dissipated %.6g J, balance error %.3g of it\n", r.dissipated,
              r.energy_error);
  return 0;
}

int main(int argc, char** argv) { return grains::io::checked_exit(program, run_main(argc, argv)); }
