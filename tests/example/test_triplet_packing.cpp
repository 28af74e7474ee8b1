// Runs examples/triplet_packing as a user would and checks what it writes. The physics check is
// free fall: before the first contact (the lowest sphere starts >= 0.08 µm above the floor, which
// it reaches after ~1.3e-4 s) every triplet falls freely and velocity Verlet is exact for a
// constant force, so K(t) = M g^2 t^2 / 2 and U(0) - U(t) = K(t), with M = U(0) / (g z_c) from the
// known cell-centre heights z_c of the start.
#include <sys/wait.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "grains_test.hpp"
#include "tool_runs.hpp"

namespace fs = std::filesystem;

namespace {

const fs::path workdir = GRAINS_EXAMPLE_WORKDIR;

/// Exit status of the example run with `args`, its stderr in `err`.
int run_example(const std::string& args, const std::string& tag, std::string* err = nullptr) {
  return grains_test::run_tool(GRAINS_TRIPLET_PACKING, args + " --quiet", workdir / tag, err);
}

using grains_test::csv_cells_without;
using grains_test::read_csv;
using grains_test::slurp;
using grains_test::Table;

bool starts_with(const std::vector<std::string>& h, const std::vector<std::string>& prefix) {
  if (h.size() < prefix.size()) return false;
  for (std::size_t i = 0; i < prefix.size(); ++i)
    if (h[i] != prefix[i]) return false;
  return true;
}

}  // namespace

TEST_CASE("triplet_packing writes the documented outputs of a tiny free-fall run", "[example]") {
  const fs::path out = workdir / "tiny";
  fs::remove_all(out);
  // 2 x 2 x 2 cells; 2e-5 s is well before the first contact.
  REQUIRE(
      run_example(
          "--cells 2,2,2 --end-time 2e-5 --output-interval 5e-6 --snapshot-interval 1e-5 --out \"" +
              out.string() + "\"",
          "tiny") == 0);

  const Table series = read_csv(out / "series.csv");
  CHECK(starts_with(series.header,
                    {"t", "phi", "z", "K_over_U", "kinetic", "potential", "dissipated"}));
  REQUIRE(series.rows.size() >= 5);  // t = 0, four intervals, and the end
  CHECK(series.column("t").back() >= 2e-5);
  CHECK(series.column("t").back() < 2e-5 + 2e-9);
  for (const auto& r : series.rows)
    for (double v : r) CHECK(std::isfinite(v));
  for (double phi : series.column("phi")) {
    CHECK(phi > 0.0);
    CHECK(phi < 1.0);
  }

  const auto t = series.column("t"), K = series.column("kinetic"), U = series.column("potential"),
             ku = series.column("K_over_U"), diss = series.column("dissipated"),
             zc = series.column("z");
  const double g = 9.81, z_centre = 0.8e-6;  // mean cell-centre height of 2 layers of 0.8 µm cells
  const double M = U[0] / (g * z_centre);
  const double m_triplet = 1672.91 * 39.85e-21;  // rho V, V from the union formula (4 digits)
  CHECK(std::abs(M / (8 * m_triplet) - 1.0) < 1e-3);
  for (std::size_t i = 1; i < t.size(); ++i) {
    const double k_exact = 0.5 * M * g * g * t[i] * t[i];
    CHECK(std::abs(K[i] - k_exact) <= 1e-9 * k_exact);
    CHECK(std::abs((U[0] - U[i]) - k_exact) <= 1e-6 * k_exact);
    CHECK(std::abs(ku[i] - K[i] / U[i]) <= 1e-12 * ku[i]);
    CHECK(diss[i] == 0.0);
    CHECK(zc[i] == 0.0);  // cells 0.8 µm apart: no two triplets within 0.15 µm of touching
  }

  const Table rdf = read_csv(out / "rdf.csv");
  CHECK(starts_with(rdf.header, {"r", "g"}));
  const Table g6 = read_csv(out / "g6.csv");
  CHECK(starts_with(g6.header, {"r", "G6"}));
  CHECK(starts_with(read_csv(out / "g6_spheres.csv").header, {"r", "G6"}));
  for (const char* h : {"zeta_n.csv", "zeta_lj.csv"}) {
    const Table z = read_csv(out / h);
    CHECK(starts_with(z.header, {"bin_lo", "bin_hi", "bin_center", "count", "density"}));
  }
  const Table spheres = read_csv(out / "final_spheres.csv");
  CHECK(spheres.header == std::vector<std::string>{"x", "y", "z", "r", "id"});
  CHECK(spheres.rows.size() == 24);
  const Table fin = read_csv(out / "final.csv");
  REQUIRE(fin.rows.size() == 1);
  CHECK(fin.column("phi")[0] == series.column("phi").back());
  CHECK(fs::exists(out / "series.pvd"));
  CHECK(fs::exists(out / "snapshot_0000.vtu"));
  CHECK(fs::exists(out / "snapshot_0002.vtu"));  // t = 0, 1e-5, 2e-5
  const Table summary = read_csv(out / "summary.csv");
  CHECK(starts_with(summary.header,
                    {"epsilon", "phi_mean", "phi_err", "z_mean", "z_err", "realizations"}));
}

TEST_CASE("triplet_packing: realizations do not depend on the thread count", "[example]") {
  std::map<int, fs::path> outs;
  for (int threads : {1, 2}) {
    outs[threads] = workdir / ("threads_" + std::to_string(threads));
    fs::remove_all(outs[threads]);
    REQUIRE(
        run_example(
            "--cells 2,2,2 --epsilon 25 --end-time 4e-6 --output-interval 2e-6 --realizations 3 "
            "--threads " +
                std::to_string(threads) + " --out \"" + outs[threads].string() + "\"",
            "threads_" + std::to_string(threads)) == 0);
  }
  for (int k = 0; k < 3; ++k) {
    const std::string sub = "realization_" + std::to_string(k);
    const std::string a = slurp(outs[1] / sub / "series.csv");
    CHECK(!a.empty());
    CHECK(a == slurp(outs[2] / sub / "series.csv"));
    CHECK(slurp(outs[1] / sub / "final_spheres.csv") == slurp(outs[2] / sub / "final_spheres.csv"));
  }
  // Different seeds give different orientations.
  CHECK(slurp(outs[1] / "realization_0" / "final_spheres.csv") !=
        slurp(outs[1] / "realization_1" / "final_spheres.csv"));
  const Table summary = read_csv(outs[1] / "summary.csv");
  CHECK(summary.column("realizations")[0] == 3.0);
  CHECK(summary.column("epsilon")[0] == 25.0);
  CHECK(std::isfinite(summary.column("phi_err")[0]));
}

TEST_CASE("triplet_packing: one realization on 2 threads writes what 1 thread writes",
          "[example][threads]") {
  // --threads 2 with one realization: both threads inside its simulation. Only the wall-time
  // columns may differ.
  std::map<int, fs::path> outs;
  for (int threads : {1, 2}) {
    outs[threads] = workdir / ("one_realization_threads_" + std::to_string(threads));
    fs::remove_all(outs[threads]);
    REQUIRE(
        run_example("--cells 6,6,6 --epsilon 25 --end-time 4e-6 --output-interval 2e-6 --threads " +
                        std::to_string(threads) + " --out \"" + outs[threads].string() + "\"",
                    "one_realization_threads_" + std::to_string(threads)) == 0);
  }
  const std::string a = slurp(outs[1] / "series.csv");
  CHECK(a.size() > 100);
  CHECK(a == slurp(outs[2] / "series.csv"));
  CHECK(slurp(outs[1] / "final_spheres.csv") == slurp(outs[2] / "final_spheres.csv"));
  const std::vector<std::string> wall{"wall_seconds", "ns_per_triplet_step", "cpu_seconds"};
  const auto f1 = csv_cells_without(outs[1] / "final.csv", wall);
  REQUIRE(f1.size() == 2);
  CHECK(f1[0].size() + wall.size() == read_csv(outs[1] / "final.csv").header.size());
  CHECK(f1 == csv_cells_without(outs[2] / "final.csv", wall));
}

TEST_CASE("triplet_packing refuses bad flags with exit code 2", "[example]") {
  std::string err;
  CHECK(run_example("--bogus", "bad_flag", &err) == 2);
  CHECK_THAT(err, grains_test::contains("not expected: --bogus"));
  CHECK(run_example("--cells 2,2", "bad_cells", &err) == 2);
  CHECK_THAT(err, grains_test::contains("--cells"));
  CHECK(run_example("--restitution 1.5", "bad_e", &err) == 2);
  CHECK_THAT(err, grains_test::contains("--restitution"));
  CHECK(run_example("--gamma-n 5e-4 --restitution 0.5", "both_dampings", &err) == 2);
  CHECK(run_example("--epsilon -1", "bad_eps", &err) == 2);
  // The stiff solve's settings: only with --stiff-damping, over-relaxation in (0, 2).
  CHECK(run_example("--stiff-relaxation 1.5", "relaxation_alone", &err) == 2);
  CHECK_THAT(err, grains_test::contains("give --stiff-damping too"));
  CHECK(run_example("--gamma-n 5e-4 --stiff-damping --stiff-relaxation 2", "relaxation_2", &err) ==
        2);
  CHECK_THAT(err, grains_test::contains("--stiff-relaxation"));
  // Conjugate gradients: Eq. 5 as printed only (they keep no bounds).
  CHECK(run_example("--gamma-n 5e-4 --stiff-damping --stiff-solver conjugate-gradient",
                    "cg_clamped", &err) == 2);
  CHECK_THAT(err, grains_test::contains("give --unclamped too"));
  CHECK(run_example("--gamma-n 5e-4 --stiff-damping --stiff-solver multilevel-conjugate-gradient",
                    "mlcg_clamped", &err) == 2);
  CHECK_THAT(err, grains_test::contains("multilevel-conjugate-gradient solves Eq. 5 as printed"));
  // Over-relaxation is Gauss-Seidel's: refused with the solvers that would ignore it.
  CHECK(run_example("--gamma-n 5e-4 --stiff-damping --unclamped --stiff-solver conjugate-gradient "
                    "--stiff-relaxation 1.5",
                    "cg_relaxation", &err) == 2);
  CHECK_THAT(err, grains_test::contains("does not use"));
  CHECK(run_example("--gamma-n 5e-4 --stiff-damping --stiff-solver accelerated-gradient "
                    "--stiff-relaxation-from 0",
                    "ag_relaxation_from", &err) == 2);
  CHECK_THAT(err, grains_test::contains("--stiff-solver accelerated-gradient does not use"));
  // The paper's literal gamma_n at a practical step: refused before any work, the limit named.
  const fs::path out = workdir / "gamma_n";
  fs::remove_all(out);
  CHECK(run_example("--cells 2,2,2 --gamma-n 5e-4 --dt 1e-9 --out \"" + out.string() + "\"",
                    "gamma_n", &err) == 2);
  CHECK_THAT(err, grains_test::contains("unsafe time step"));
  CHECK_THAT(err, grains_test::contains("damping"));
  CHECK(!fs::exists(out / "series.csv"));
  // Runaway inputs, refused before any work (docs/reliability.md).
  const fs::path runaway = workdir / "runaway";
  fs::remove_all(runaway);
  const std::string to = " --out \"" + runaway.string() + "\"";
  CHECK(run_example("--cells 1000,1000,1000" + to, "too_big", &err) == 2);
  CHECK_THAT(err, grains_test::contains("GB"));
  CHECK(run_example("--cells 2,2,2 --snapshot-interval 1e-30" + to, "tiny_interval", &err) == 2);
  CHECK_THAT(err, grains_test::contains("shorter than the time step"));
  CHECK(run_example("--cells 2,2,2 --dt 1e-300" + to, "tiny_dt", &err) == 2);
  CHECK_THAT(err, grains_test::contains("--max-steps"));
  CHECK(run_example("--cells 2,2,2 --end-time 1e300" + to, "long_run", &err) == 2);
  CHECK_THAT(err, grains_test::contains("--max-steps"));
  CHECK(!fs::exists(runaway / "series.csv"));
}

namespace {
/// Starts the example with `args` in the background, waits for its first checkpoint, lets it run
/// `delay` seconds more, sends `signal`, and returns its exit status (128 + signal when it died
/// of it or exited by it).
int run_and_signal(const std::string& args, const fs::path& out, const char* signal, double delay,
                   const std::string& tag) {
  fs::create_directories(workdir);
  const fs::path rc = workdir / (tag + ".rc");
  fs::remove(rc);
  const std::string script =
      std::string("\"") + GRAINS_TRIPLET_PACKING + "\" " + args + " --quiet --out \"" +
      out.string() + "\" > \"" + (workdir / (tag + ".stdout")).string() + "\" 2> \"" +
      (workdir / (tag + ".stderr")).string() + "\" & p=$!; while [ ! -f \"" +
      (out / "checkpoint.grains").string() +
      "\" ] && kill -0 $p 2>/dev/null; do sleep 0.01; done; sleep " + std::to_string(delay) +
      "; kill -" + signal + " $p; wait $p; echo $? > \"" + rc.string() + "\"";
  const std::string cmd = "bash -c '" + script + "'";
  REQUIRE(std::system(cmd.c_str()) == 0);
  return std::stoi(slurp(rc));
}
}  // namespace

TEST_CASE("triplet_packing: a run stopped by SIGINT or SIGKILL resumes to the uninterrupted result",
          "[example][checkpoint]") {
  // Checkpoints every 2e-5 s of a 1e-3 s run that lands a bed (contacts, walls): stopped a moment
  // after its first checkpoint, then resumed. Only the wall-time columns may differ. (SIGTERM takes
  // SIGINT's path, exit code 143.)
  const std::string flags =
      "--cells 4,4,4 --end-time 1e-3 --output-interval 1e-5 --snapshot-interval 2e-4 "
      "--checkpoint-interval 2e-5";
  const fs::path whole = workdir / "resume_whole";
  fs::remove_all(whole);
  REQUIRE(run_example(flags + " --out \"" + whole.string() + "\"", "resume_whole") == 0);
  const std::vector<std::string> wall{"wall_seconds", "ns_per_triplet_step", "cpu_seconds"};
  const auto final_whole = csv_cells_without(whole / "final.csv", wall);
  REQUIRE(final_whole.size() == 2);
  REQUIRE(read_csv(whole / "final.csv").column("z")[0] > 3.0);  // a bed, with live contacts

  for (const auto& [signal, status] :
       std::vector<std::pair<std::string, int>>{{"INT", 130}, {"KILL", 137}}) {
    INFO("signal " << signal);
    const fs::path out = workdir / ("resume_" + signal);
    fs::remove_all(out);
    REQUIRE(run_and_signal(flags, out, signal.c_str(), 0.1, "resume_" + signal) == status);
    if (signal != "KILL") {
      const std::string err = slurp(workdir / ("resume_" + signal + ".stderr"));
      CHECK(err.find("--resume " + out.string()) != std::string::npos);
      CHECK(slurp(out / "run.txt").find("interrupted by signal") != std::string::npos);
    }
    CHECK(!fs::exists(out / "final.csv"));
    std::string err;
    REQUIRE(run_example("--resume \"" + out.string() + "\"", "resume_" + signal + "_continued",
                        &err) == 0);
    for (const char* f : {"series.csv", "final_spheres.csv", "rdf.csv", "g6.csv", "series.pvd",
                          "snapshot_0003.vtu"})
      CHECK(slurp(whole / f) == slurp(out / f));
    CHECK(csv_cells_without(out / "final.csv", wall) == final_whole);
  }
}

TEST_CASE("triplet_packing: a finished run continues to a later --end-time as if run that long",
          "[example][checkpoint]") {
  const std::string flags =
      "--cells 3,3,6 --output-interval 1e-5 --snapshot-interval 1e-4 --checkpoint-interval 5e-5";
  const fs::path whole = workdir / "extend_whole", part = workdir / "extend_part";
  for (const auto& d : {whole, part}) fs::remove_all(d);
  REQUIRE(run_example(flags + " --end-time 4e-4 --out \"" + whole.string() + "\"",
                      "extend_whole") == 0);
  // 2.2e-4 s is not a whole number of rows: the continued run must drop the short last row.
  REQUIRE(run_example(flags + " --end-time 2.2e-4 --out \"" + part.string() + "\"",
                      "extend_part") == 0);
  REQUIRE(run_example("--resume \"" + part.string() + "\" --end-time 4e-4", "extend_continued") ==
          0);
  for (const char* f : {"series.csv", "final_spheres.csv", "rdf.csv", "g6.csv", "series.pvd"})
    CHECK(slurp(whole / f) == slurp(part / f));
  const std::vector<std::string> wall{"wall_seconds", "ns_per_triplet_step", "cpu_seconds"};
  CHECK(csv_cells_without(part / "final.csv", wall) ==
        csv_cells_without(whole / "final.csv", wall));
  // A run killed before its first checkpoint (only config.toml and early rows): --resume starts
  // it again from the first step.
  const fs::path early = workdir / "extend_early";
  fs::remove_all(early);
  REQUIRE(run_example(flags + " --end-time 2.2e-4 --out \"" + early.string() + "\"",
                      "extend_early") == 0);
  fs::remove(early / "checkpoint.grains");
  REQUIRE(run_example("--resume \"" + early.string() + "\" --end-time 4e-4",
                      "extend_early_again") == 0);
  CHECK(slurp(whole / "series.csv") == slurp(early / "series.csv"));
  CHECK(slurp(whole / "final_spheres.csv") == slurp(early / "final_spheres.csv"));
  // An end time before the time the checkpoint reached is refused (exit 2), the folder untouched.
  std::string err;
  const std::string series_before = slurp(part / "series.csv");
  CHECK(run_example("--resume \"" + part.string() + "\" --end-time 2e-4", "resume_backwards",
                    &err) == 2);
  CHECK(err.find("continues forward only") != std::string::npos);
  CHECK(err.find(part.string()) != std::string::npos);
  CHECK(slurp(part / "series.csv") == series_before);
  // Other flags cannot change on resuming; a folder without a run is refused.
  CHECK(run_example("--resume \"" + part.string() + "\" --friction 0.5", "resume_refused", &err) ==
        2);
  CHECK(err.find("cannot change") != std::string::npos);
  CHECK(run_example("--resume \"" + (workdir / "no_such_run").string() + "\"", "resume_missing",
                    &err) == 2);
  CHECK(err.find("config.toml") != std::string::npos);
}

TEST_CASE("triplet_packing: a bed too thin for the virtual box gives phi = nan, not a failed run",
          "[example]") {
  // Nine triplets in one layer settle 0.4 µm down by 0.5 ms: their top layer lies below the
  // virtual box's floor 0.3 µm above the wall (was: the run failed at its last row, exit 1).
  std::string err;
  fs::remove_all(workdir / "thin");  // (a folder holds one run: an earlier test run's is refused)
  REQUIRE(run_example("--cells 3,3,1 --end-time 5e-4 --out " + (workdir / "thin").string(), "thin",
                      &err) == 0);
  const auto f = read_csv(workdir / "thin" / "final.csv");
  CHECK(std::isnan(f.column("phi")[0]));
  CHECK(std::isnan(f.column("z")[0]));
  const auto s = read_csv(workdir / "thin" / "series.csv");
  CHECK(std::isfinite(s.column("phi")[0]));  // the lattice at the start fills the box
}

TEST_CASE(
    "triplet_packing --config repeats a run from its config.toml; the command line wins over the "
    "file",
    "[example]") {
  const fs::path a = workdir / "config_a", b = workdir / "config_b", c = workdir / "config_c";
  for (const auto& d : {a, b, c}) fs::remove_all(d);
  // (A repeated flag, a list among them: the last wins.)
  REQUIRE(run_example(
              "--cells 3,3,3 --cells 2,2,2 --epsilon 25 --friction 0.25 --end-time 2e-5 --out \"" +
                  a.string() + "\"",
              "config_a") == 0);
  const std::string config = slurp(a / "config.toml");
  CHECK_THAT(config, grains_test::contains("cells = [2, 2, 2]"));
  CHECK_THAT(config, grains_test::contains("epsilon = 25\n"));
  CHECK_THAT(config,
             grains_test::contains("end-time = 2.0000000000000002e-05\n"));  // all 17 digits
  // The same run from the file, in another folder: the same trajectory to the bit.
  REQUIRE(
      run_example("--config \"" + (a / "config.toml").string() + "\" --out \"" + b.string() + "\"",
                  "config_b") == 0);
  CHECK(slurp(a / "series.csv").size() > 100);
  CHECK(slurp(a / "series.csv") == slurp(b / "series.csv"));
  CHECK(slurp(a / "final_spheres.csv") == slurp(b / "final_spheres.csv"));
  std::string rest_a = config, rest_b = slurp(b / "config.toml");
  rest_a.erase(rest_a.find("out = "),
               rest_a.find('\n', rest_a.find("out = ")) - rest_a.find("out = "));
  rest_b.erase(rest_b.find("out = "),
               rest_b.find('\n', rest_b.find("out = ")) - rest_b.find("out = "));
  CHECK(rest_a == rest_b);
  // A flag on the command line wins over the file, and is what the new folder records (ε acts
  // from the first step; the beds touch only later).
  REQUIRE(run_example("--config \"" + (a / "config.toml").string() + "\" --epsilon 50 --out \"" +
                          c.string() + "\"",
                      "config_c") == 0);
  CHECK_THAT(slurp(c / "config.toml"), grains_test::contains("epsilon = 50\n"));
  CHECK(slurp(a / "series.csv") != slurp(c / "series.csv"));
  // A key that is no flag, a bad value in the file, a missing file: one line, exit 2.
  const fs::path bad = workdir / "config_bad.toml";
  std::string err;
  std::ofstream(bad) << "cells = [2, 2, 2]\nfrction = 0.5\n";
  CHECK(run_example("--config \"" + bad.string() + "\"", "config_bad_key", &err) == 2);
  CHECK_THAT(err, grains_test::contains("no flag 'frction'"));
  std::ofstream(bad) << "cells = [2, 2, 2]\nrestitution = 1.5\n";
  CHECK(run_example("--config \"" + bad.string() + "\"", "config_bad_value", &err) == 2);
  CHECK_THAT(err, grains_test::contains("--restitution: must be in (0, 1], got 1.5"));
  CHECK(run_example("--config \"" + (workdir / "no_such.toml").string() + "\"", "config_missing",
                    &err) == 2);
  CHECK_THAT(err, grains_test::contains("no_such.toml"));
  CHECK(std::count(err.begin(), err.end(), '\n') == 1);
}

TEST_CASE("triplet_packing: --version and --help; numbers are decimal and finite", "[example]") {
  std::string err;
  CHECK(run_example("--version", "version", &err) == 0);
  CHECK_THAT(slurp(workdir / "version.stdout"),
             grains_test::contains("triplet_packing (grains " GRAINS_VERSION ")"));
  CHECK(run_example("--help", "help", &err) == 0);
  CHECK_THAT(slurp(workdir / "help.stdout"), grains_test::contains("--config FILE"));
  CHECK(run_example("--seed 0x10", "seed_hex", &err) == 2);  // (CLI11 alone reads 16)
  CHECK_THAT(err, grains_test::contains("--seed: needs an integer, got '0x10'"));
  CHECK(run_example("--friction nan", "friction_nan", &err) == 2);
  CHECK_THAT(err, grains_test::contains("--friction: needs a finite number, got 'nan'"));
  CHECK(run_example("--out a#b", "hash_out", &err) == 2);
  CHECK_THAT(err, grains_test::contains("'#'"));
}

TEST_CASE(
    "triplet_packing writes both phi, the z variants, the box top and the wall gaps; "
    "--phi-definition picks "
    "the summary's phi",
    "[example][definitions]") {
  // The initial lattice after 10 steps (fallen 5e-16 m): every body centre of mass in the virtual
  // box (0.3 µm inside the walls; the cell centres lie 0.4 µm inside), the top layer on its top
  // face (weight 1/2), so phi_whole_bodies = N^2 (K - 1/2) V_t / V_box, with V_t the triplet's
  // union volume: three balls less the two big-small lenses (the small spheres are 0.39 µm apart,
  // disjoint).
  const fs::path out = workdir / "definitions";
  fs::remove_all(out);
  REQUIRE(run_example(
              "--cells 3,3,3 --end-time 1e-8 --phi-definition whole-bodies --out " + out.string(),
              "definitions") == 0);
  const double a = 0.1e-6, b = 0.2e-6, d = 0.225e-6, a0 = 0.8e-6, pi = std::acos(-1.0), N = 3,
               K = 3;
  const double lens = pi * (a + b - d) * (a + b - d) *
                      (d * d + 2 * d * a - 3 * a * a + 2 * d * b + 6 * a * b - 3 * b * b) /
                      (12 * d);
  const double v_t = 4.0 / 3.0 * pi * (b * b * b + 2 * a * a * a) - 2 * lens;
  const double top = (K - 0.5) * a0, v_box = (N * a0 - 0.6e-6) * (N * a0 - 0.6e-6) * (top - 0.3e-6);
  const auto f = read_csv(out / "final.csv");
  CHECK(f.column("phi_whole_bodies")[0] == Approx(N * N * (K - 0.5) * v_t / v_box).epsilon(1e-6));
  CHECK(f.column("box_top")[0] == Approx(top).epsilon(1e-6));
  CHECK(f.column("phi_selected")[0] == f.column("phi_whole_bodies")[0]);
  CHECK(read_csv(out / "summary.csv").column("phi_mean")[0] == f.column("phi_whole_bodies")[0]);
  CHECK(f.column("phi")[0] <
        f.column("phi_whole_bodies")[0]);  // the exact volume: less than whole bodies here
  // No triplet touches another at the start: every z is 0; the gaps lie between 0 and half a cell.
  for (const char* z : {"z", "z_offset_0.05", "z_ratio_1.15"}) CHECK(f.column(z)[0] == 0.0);
  const auto s = read_csv(out / "series.csv");
  const std::vector<std::string> walls{"lateral_gap_x_lo", "lateral_gap_x_hi", "lateral_gap_y_lo",
                                       "lateral_gap_y_hi"};
  double least = 1.0;
  for (const auto& w : walls) {
    const double g = s.column(w)[0];
    CHECK(g > 0.0);
    CHECK(g < a0 / 2);
    least = std::min(least, g);
  }
  CHECK(s.column("lateral_gap")[0] == least);
  CHECK(s.column("phi_whole_bodies")[0] == Approx(N * N * (K - 0.5) * v_t / v_box).epsilon(1e-6));
  CHECK_THAT(slurp(out / "config.toml"),
             grains_test::contains("phi-definition = \"whole-bodies\""));
}

namespace {
/// The spheres of final_spheres.csv grouped by body id: (centre, radius) each.
std::map<int, std::vector<std::pair<Eigen::Vector3d, double>>> spheres_by_body(
    const fs::path& file) {
  const auto t = read_csv(file);
  const auto x = t.column("x"), y = t.column("y"), z = t.column("z"), r = t.column("r"),
             id = t.column("id");
  std::map<int, std::vector<std::pair<Eigen::Vector3d, double>>> bodies;
  for (std::size_t k = 0; k < x.size(); ++k)
    bodies[int(id[k])].push_back({Eigen::Vector3d(x[k], y[k], z[k]), r[k]});
  return bodies;
}
}  // namespace

TEST_CASE("triplet_packing --placement large-sphere puts the large spheres on the cell centres",
          "[example][definitions]") {
  const double a0 = 0.8e-6;
  for (const std::string placement : {"centre-of-mass", "large-sphere"}) {
    INFO(placement);
    const fs::path out = workdir / ("placement_" + placement);
    fs::remove_all(out);
    REQUIRE(run_example(
                "--cells 4,4,8 --end-time 1e-8 --placement " + placement + " --out " + out.string(),
                "placement_" + placement) == 0);
    const auto bodies = spheres_by_body(out / "final_spheres.csv");
    REQUIRE(bodies.size() == 128);
    std::size_t on_centre = 0;
    for (const auto& [id, spheres] : bodies) {
      const auto large =
          std::max_element(spheres.begin(), spheres.end(),
                           [](const auto& p, const auto& q) { return p.second < q.second; });
      Eigen::Vector3d cell;
      for (int k = 0; k < 3; ++k) cell[k] = (std::floor(large->first[k] / a0) + 0.5) * a0;
      on_centre += (large->first - cell).norm() < 1e-13;  // (fallen 5e-16 m in the 10 steps)
    }
    CHECK(on_centre == (placement == "large-sphere" ? 128u : 0u));
  }
}

TEST_CASE("triplet_packing --orientations euler crowds the body axes at the poles, so3 does not",
          "[example][definitions]") {
  // The triplet's third principal axis is its plane's normal. Uniform on SO(3) its z component's
  // magnitude is uniform (mean 1/2); with uniform ZYZ Euler angles it is |cos θ|, θ uniform (mean
  // 2/π = 0.637). 512 bodies: either mean lies more than 5 standard errors from the midpoint.
  for (const std::string draw : {"so3", "euler"}) {
    INFO(draw);
    const fs::path out = workdir / ("orientations_" + draw);
    fs::remove_all(out);
    REQUIRE(run_example(
                "--cells 8,8,8 --end-time 1e-8 --orientations " + draw + " --out " + out.string(),
                "orientations_" + draw) == 0);
    const auto bodies = spheres_by_body(out / "final_spheres.csv");
    REQUIRE(bodies.size() == 512);
    double sum = 0.0;
    for (const auto& [id, s] : bodies) {
      REQUIRE(s.size() == 3);
      sum += std::abs((s[1].first - s[0].first).cross(s[2].first - s[0].first).normalized().z());
    }
    const double mean = sum / 512.0, mid = 0.5 * (0.5 + 2.0 / std::acos(-1.0));
    if (draw == "so3")
      CHECK(mean < mid);
    else
      CHECK(mean > mid);
  }
}

TEST_CASE("triplet_packing --wall-cohesion holds the cohesive aggregate at the side walls",
          "[example][definitions]") {
  // At 31 zJ the falling lattice contracts away from the side walls (the paper's explanation of
  // its cohesive beds' low phi): the mean gap to the four side walls grows from 0.09 µm to about
  // 0.35 µm by 0.3 ms. With Eq. 9 between the triplets and the walls the outer layer stays at the
  // walls (its centres 0.4 µm from them lie in the walls' window R_eff < h < 1.5 R_eff).
  std::map<bool, double> gap;
  for (const bool walls : {false, true}) {
    const fs::path out = workdir / (walls ? "wall_cohesion" : "wall_cohesion_off");
    fs::remove_all(out);
    REQUIRE(run_example("--epsilon 31 --end-time 3e-4 " +
                            std::string(walls ? "--wall-cohesion " : "") + "--out " + out.string(),
                        out.filename().string()) == 0);
    const auto s = read_csv(out / "series.csv");
    const std::size_t last = s.rows.size() - 1;
    gap[walls] = 0.25 * (s.column("lateral_gap_x_lo")[last] + s.column("lateral_gap_x_hi")[last] +
                         s.column("lateral_gap_y_lo")[last] + s.column("lateral_gap_y_hi")[last]);
    if (walls)
      CHECK_THAT(slurp(out / "config.toml"), grains_test::contains("wall-cohesion = true"));
  }
  CHECK(gap[false] > 2.5e-7);
  CHECK(gap[true] < 0.5 * gap[false]);
  std::string err;
  CHECK(run_example(
            "--wall-cohesion --end-time 1e-6 --out " + (workdir / "wall_cohesion_dry").string(),
            "wc_dry", &err) == 2);
  CHECK_THAT(err, grains_test::contains("give an --epsilon > 0"));
}

TEST_CASE(
    "triplet_packing --paper starts at the paper's initial phi when it is counted by whole bodies",
    "[example][definitions]") {
  // The paper: "The initial packing densities were about 9.20e-2 for all cases." The lattice of
  // --paper after 10 steps: whole bodies (the top layer on the box's top face, half each) give it;
  // the exact solid volume in the same box gives 0.0851.
  for (const std::uint64_t seed : {1u, 2u}) {
    const fs::path out = workdir / ("paper_start_" + std::to_string(seed));
    fs::remove_all(out);
    REQUIRE(run_example("--paper --end-time 1e-8 --phi-definition whole-bodies --seed " +
                            std::to_string(seed) + " --out " + out.string(),
                        "paper_start") == 0);
    const auto f = read_csv(out / "final.csv");
    CHECK(std::abs(f.column("phi_whole_bodies")[0] - 0.0920) <= 0.0015);
    CHECK(std::abs(f.column("phi")[0] - 0.0851) <= 0.0005);
    CHECK(read_csv(out / "summary.csv").column("phi_mean")[0] == f.column("phi_whole_bodies")[0]);
  }
}

TEST_CASE(
    "triplet_packing's summary of one realization prints its values, of several their means and "
    "errors",
    "[example]") {
  const fs::path one = workdir / "summary_one", two = workdir / "summary_two";
  for (const auto& d : {one, two}) fs::remove_all(d);
  REQUIRE(run_example("--cells 2,2,2 --end-time 1e-6 --out " + one.string(), "summary_one") == 0);
  const std::string out1 = slurp(workdir / "summary_one.stdout");
  CHECK(out1.find("+-") == std::string::npos);
  CHECK_THAT(out1, grains_test::contains("\nt_end "));
  REQUIRE(run_example("--cells 2,2,2 --end-time 1e-6 --realizations 2 --out " + two.string(),
                      "summary_two") == 0);
  CHECK_THAT(slurp(workdir / "summary_two.stdout"),
             grains_test::contains("mean +- standard error"));
}
