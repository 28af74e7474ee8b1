// One folder holds one run (docs/reliability.md, "One folder, one run"): triplet_packing run as a
// hostile user would — two runs on one folder, a folder reused, another run's checkpoint copied
// in, files edited behind a checkpoint, a finished run extended, signals on several
// realizations, runaway and stiff inputs, defaults derived from tiny end times.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "grains_test.hpp"
#include "tool_runs.hpp"

extern char** environ;

namespace fs = std::filesystem;

namespace {

const fs::path workdir = fs::path(GRAINS_EXAMPLE_WORKDIR) / "run_folder";

int tp(const std::string& args, const std::string& tag, std::string* err = nullptr) {
  return grains_test::run_tool(GRAINS_TRIPLET_PACKING, args + " --quiet", workdir / tag, err);
}
std::string q(
    const fs::path& p) {  // (appended, not operator+: GCC 12 warns falsely on that at -O3)
  std::string s(1, '"');
  s += p.string();
  s += '"';
  return s;
}
using grains_test::slurp;

/// triplet_packing started in the background (stdout, stderr to workdir/tag.*): its pid.
pid_t start(const std::string& args, const std::string& tag) {
  fs::create_directories(workdir);
  const std::string cmd = std::string("exec \"") + GRAINS_TRIPLET_PACKING + "\" " + args +
                          " --quiet > " + q(workdir / (tag + ".stdout")) + " 2> " +
                          q(workdir / (tag + ".stderr"));
  const char* argv[] = {"sh", "-c", cmd.c_str(), nullptr};
  pid_t pid = 0;
  REQUIRE(posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ) == 0);
  return pid;
}
/// Waits until `file` exists (or the process ended): whether it does.
bool wait_for(const fs::path& file, pid_t pid) {
  for (int k = 0; k < 60000; ++k) {
    if (fs::exists(file)) return true;
    if (::kill(pid, 0) != 0) return fs::exists(file);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}
/// The exit code of a started run (128 + signal if a signal killed it).
int finish(pid_t pid) {
  int status = 0;
  REQUIRE(::waitpid(pid, &status, 0) == pid);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}
/// The files under `dir` (relative paths), sorted, without the lock file.
std::vector<std::string> files_under(const fs::path& dir) {
  std::vector<std::string> v;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename() != ".lock")
      v.push_back(fs::relative(e.path(), dir).string());
  std::sort(v.begin(), v.end());
  return v;
}
/// Every file of `a` and `b` the same bytes (final tables and run.txt without their wall times).
void check_same_outputs(const fs::path& a, const fs::path& b) {
  const std::vector<std::string> time_columns{"wall_seconds", "ns_per_triplet_step", "cpu_seconds"};
  REQUIRE(files_under(a) == files_under(b));
  for (const auto& f : files_under(a)) {
    INFO(f);
    const fs::path name = fs::path(f).filename();
    if (name == "run.txt" || name == "checkpoint.grains" || name == "config.toml")
      continue;  // wall times, paths
    if (name == "final.csv" || name == "final_summary.csv")
      CHECK(grains_test::csv_cells_without(a / f, time_columns) ==
            grains_test::csv_cells_without(b / f, time_columns));
    else
      CHECK(slurp(a / f) == slurp(b / f));
  }
}

}  // namespace

TEST_CASE(
    "triplet_packing: a folder in use by another run is refused, and nothing is written there",
    "[example][folder]") {
  const fs::path dir = workdir / "locked";
  fs::remove_all(dir);
  fs::create_directories(dir);
  // A lock held by this process stands for a running run: flock is per open file description.
  const int fd = ::open((dir / ".lock").c_str(), O_RDWR | O_CREAT, 0644);
  REQUIRE(fd >= 0);
  REQUIRE(::flock(fd, LOCK_EX | LOCK_NB) == 0);
  REQUIRE(::write(fd, "4242\n", 5) == 5);
  std::string err;
  CHECK(tp("--cells 2,2,2 --end-time 1e-6 --out " + q(dir), "locked", &err) == 2);
  CHECK_THAT(err, grains_test::contains(dir.string() + " is in use by another run (pid 4242"));
  // A resume too, though no config.toml is there yet (the run has not reached its first
  // checkpoint).
  CHECK(tp("--resume " + q(dir), "locked_resume", &err) == 2);
  CHECK_THAT(err, grains_test::contains(dir.string() + " is in use by another run (pid 4242"));
  CHECK(files_under(dir).empty());
  ::close(fd);  // the holder ends: the folder is free at once (no stale lock)
  // An --out that is a regular file or a FIFO is no folder: refused, left as it was.
  const fs::path file = workdir / "out_file", fifo = workdir / "out_fifo";
  fs::remove(file);
  fs::remove(fifo);
  std::ofstream(file) << "mine\n";
  REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
  for (const auto& p : {file, fifo}) {
    CHECK(tp("--cells 2,2,2 --end-time 1e-6 --out " + q(p), "out_not_folder", &err) == 2);
    CHECK_THAT(err, grains_test::contains("--out " + p.string() + " exists and is not a folder"));
  }
  CHECK(slurp(file) == "mine\n");
  CHECK(fs::is_fifo(fifo));
  CHECK(tp("--cells 2,2,2 --end-time 1e-6 --out " + q(dir), "locked_free") == 0);

  // Two real runs: the second, started while the first runs, is refused; the first's series.csv
  // holds its rows only, each whole.
  const fs::path shared = workdir / "two_runs";
  fs::remove_all(shared);
  const pid_t first = start(
      "--cells 3,3,3 --end-time 2e-3 --checkpoint-interval 1e-4 --out " + q(shared), "two_runs_1");
  REQUIRE(wait_for(shared / "checkpoint.grains", first));
  CHECK(tp("--seed 2 --cells 3,3,3 --end-time 2e-3 --checkpoint-interval 1e-4 --out " + q(shared),
           "two_runs_2", &err) == 2);
  CHECK_THAT(err, grains_test::contains("is in use by another run (pid " + std::to_string(first)));
  CHECK(tp("--resume " + q(shared), "two_runs_resume", &err) == 2);
  CHECK_THAT(err, grains_test::contains("is in use by another run"));
  ::kill(first, SIGTERM);
  CHECK(finish(first) == 143);
  CHECK_THAT(slurp(shared / "config.toml"), grains_test::contains("seed = 1\n"));
  std::ifstream series(shared / "series.csv");
  std::string line;
  std::getline(series, line);
  const auto columns = std::count(line.begin(), line.end(), ',');
  int rows = 0;
  for (; std::getline(series, line); ++rows)
    CHECK(std::count(line.begin(), line.end(), ',') == columns);
  CHECK(rows > 1);
}

TEST_CASE(
    "triplet_packing: a new run into another run's folder is refused; --overwrite removes that "
    "run's files first",
    "[example][folder]") {
  const fs::path dir = workdir / "reused";
  fs::remove_all(dir);
  REQUIRE(
      tp("--cells 2,2,2 --end-time 1e-5 --output-interval 1e-6 --snapshot-interval 1e-6 --out " +
             q(dir),
         "reused_1") == 0);
  REQUIRE(fs::exists(dir / "snapshot_0010.vtu"));
  std::ofstream(dir / "notes.txt") << "the user's own file\n";
  const std::string series = slurp(dir / "series.csv");
  std::string err;
  CHECK(tp("--seed 2 --cells 2,2,2 --end-time 1e-5 --out " + q(dir), "reused_2", &err) == 2);
  CHECK_THAT(err, grains_test::contains("holds the outputs of another run"));
  CHECK_THAT(err, grains_test::contains("--overwrite"));
  CHECK(slurp(dir / "series.csv") == series);
  // With --overwrite: the old snapshots are gone (this run writes two), the user's file stays.
  REQUIRE(
      tp("--seed 2 --cells 2,2,2 --end-time 1e-5 --snapshot-interval 0 --overwrite --out " + q(dir),
         "reused_3") == 0);
  CHECK(fs::exists(dir / "snapshot_0001.vtu"));
  CHECK(!fs::exists(dir / "snapshot_0002.vtu"));
  CHECK(!fs::exists(dir / "snapshot_0010.vtu"));
  CHECK(slurp(dir / "notes.txt") == "the user's own file\n");
  CHECK_THAT(slurp(dir / "config.toml"), grains_test::contains("seed = 2\n"));
  // --overwrite is for new runs only.
  CHECK(tp("--resume " + q(dir) + " --overwrite", "reused_resume", &err) == 2);
  CHECK_THAT(err, grains_test::contains("--overwrite cannot change"));
}

TEST_CASE(
    "triplet_packing: a checkpoint continues only its own run and the files it was written beside",
    "[example][folder][checkpoint]") {
  const std::string flags =
      "--cells 2,2,2 --end-time 2e-5 --output-interval 1e-6 --snapshot-interval 5e-6";
  const fs::path one = workdir / "own_seed1", two = workdir / "own_seed2";
  for (const auto& d : {one, two}) fs::remove_all(d);
  REQUIRE(tp(flags + " --out " + q(one), "own_1") == 0);
  REQUIRE(tp(flags + " --seed 2 --out " + q(two), "own_2") == 0);
  std::string err;
  // Another seed's checkpoint copied in: refused, naming the field.
  const fs::path copy = workdir / "own_copied";
  fs::remove_all(copy);
  fs::copy(two, copy);
  fs::remove(copy / ".lock");
  fs::copy_file(one / "checkpoint.grains", copy / "checkpoint.grains",
                fs::copy_options::overwrite_existing);
  const std::string series = slurp(copy / "series.csv");
  CHECK(tp("--resume " + q(copy) + " --end-time 3e-5", "own_copied", &err) == 2);
  CHECK_THAT(err, grains_test::contains("belongs to another run"));
  CHECK_THAT(err, grains_test::contains("seed = 1"));
  CHECK_THAT(err, grains_test::contains("seed = 2"));
  CHECK(slurp(copy / "series.csv") == series);
  // series.csv or a snapshot changed behind the checkpoint: refused, naming the file.
  for (const std::string file : {"series.csv", "snapshot_0002.vtu"}) {
    INFO(file);
    const fs::path edited = workdir / ("own_edited_" + file);
    fs::remove_all(edited);
    fs::copy(one, edited);
    fs::remove(edited / ".lock");
    std::string text = slurp(edited / file);
    text[text.size() / 2] = text[text.size() / 2] == '1' ? '2' : '1';
    std::ofstream(edited / file, std::ios::binary) << text;
    CHECK(tp("--resume " + q(edited) + " --end-time 3e-5", "own_edited", &err) == 2);
    CHECK_THAT(err, grains_test::contains(file + " in " + edited.string() +
                                          " was changed since its checkpoint"));
  }
  // The same folder untouched continues.
  CHECK(tp("--resume " + q(one) + " --end-time 3e-5", "own_continued") == 0);
  // A run killed before its first checkpoint leaves no config.toml: nothing to resume.
  const fs::path early = workdir / "own_killed_early";
  fs::remove_all(early);
  const pid_t p = start("--cells 3,3,3 --end-time 2e-3 --checkpoint-interval 0 --out " + q(early),
                        "own_killed");
  REQUIRE(wait_for(early / "snapshot_0000.vtu", p));
  ::kill(p, SIGKILL);
  CHECK(finish(p) == 128 + SIGKILL);
  CHECK(!fs::exists(early / "config.toml"));
  CHECK(tp("--resume " + q(early), "own_killed_resume", &err) == 2);
  CHECK_THAT(err, grains_test::contains("no config.toml there"));
}

TEST_CASE(
    "triplet_packing: a finished run extended equals the single longer run, snapshots and "
    "series.pvd included",
    "[example][folder][checkpoint]") {
  // 2.2e-4 s is no whole number of rows (nor of snapshot intervals): its last row and its end
  // snapshot are off the schedule and must not shift the longer run's.
  const std::string flags =
      "--cells 2,2,3 --output-interval 5e-6 --snapshot-interval 3e-5 --checkpoint-interval 2e-5";
  const fs::path whole = workdir / "extend_whole", part = workdir / "extend_part";
  for (const auto& d : {whole, part}) fs::remove_all(d);
  REQUIRE(tp(flags + " --end-time 3e-4 --out " + q(whole), "extend_whole") == 0);
  REQUIRE(tp(flags + " --end-time 2.2e-4 --out " + q(part), "extend_part") == 0);
  REQUIRE(tp("--resume " + q(part) + " --end-time 3e-4", "extend_continued") == 0);
  check_same_outputs(whole, part);
}

TEST_CASE(
    "triplet_packing: SIGINT on several realizations prints a resume command that finishes them "
    "all",
    "[example][folder][checkpoint]") {
  const std::string flags =
      "--realizations 2 --cells 3,3,3 --end-time 1e-3 --checkpoint-interval 5e-5";
  const fs::path whole = workdir / "realizations_whole",
                 cut = workdir / "realizations cut";  // (a space: quoting)
  for (const auto& d : {whole, cut}) fs::remove_all(d);
  REQUIRE(tp(flags + " --threads 2 --out " + q(whole), "realizations_whole") == 0);
  for (const auto& [signal, code] :
       std::vector<std::pair<int, int>>{{SIGINT, 130}, {SIGHUP, 129}}) {
    INFO("signal " << signal);
    fs::remove_all(cut);
    const pid_t p = start(flags + " --threads 2 --out " + q(cut), "realizations_cut");
    REQUIRE(wait_for(cut / "realization_1" / "checkpoint.grains", p));
    ::kill(p, signal);
    REQUIRE(finish(p) == code);
    const std::string err = slurp(workdir / "realizations_cut.stderr");
    const std::string command = "--resume '" + cut.string() + "'";
    REQUIRE_THAT(err, grains_test::contains("continue with: triplet_packing " + command));
    CHECK(!fs::exists(cut / "final_summary.csv"));
    // The printed command, as a shell reads it, on another thread count.
    REQUIRE(tp(command + " --threads 1", "realizations_resumed") == 0);
    check_same_outputs(whole, cut);
  }
}

TEST_CASE(
    "triplet_packing: runaway and stiff inputs are refused naming the flag; defaults fit any end "
    "time",
    "[example][folder]") {
  std::string err;
  const fs::path dir = workdir / "runaway";
  fs::remove_all(dir);
  // The paper's gamma_n integrated explicitly (a 1.5e-14 s step): refused, naming --stiff-damping.
  CHECK(tp("--cells 2,2,2 --gamma-n 5e-4 --out " + q(dir), "stiff", &err) == 2);
  CHECK_THAT(err, grains_test::contains("give --stiff-damping"));
  CHECK(!fs::exists(dir));
  // A weak gamma_n stays explicit at about the default step.
  CHECK(tp("--cells 2,2,2 --gamma-n 5e-9 --end-time 1e-7 --out " + q(dir), "weak", &err) == 0);
  // A step no machine finishes in a week: refused with the estimate.
  CHECK(tp("--cells 2,2,2 --dt 1e-18 --overwrite --out " + q(dir), "tiny_dt", &err) == 2);
  CHECK_THAT(err, grains_test::contains("the default --max-steps (a week's steps)"));
  CHECK_THAT(err, grains_test::contains("days"));
  // An end time of a few steps: the intervals derived from it are raised to one step...
  fs::remove_all(dir);
  CHECK(tp("--cells 2,2,2 --end-time 1e-8 --out " + q(dir), "few_steps", &err) == 0);
  CHECK(fs::exists(dir / "final.csv"));
  // ... while an interval the user gave is still refused.
  CHECK(tp("--cells 2,2,2 --end-time 1e-8 --checkpoint-interval 5e-10 --overwrite --out " + q(dir),
           "few_steps_given", &err) == 2);
  CHECK_THAT(err,
             grains_test::contains("--checkpoint-interval 5e-10 s is shorter than the time step"));
  // An end time short of one step is the user's value: refused, not a run of no step.
  CHECK(tp("--cells 2,2,2 --end-time 4.9e-324 --overwrite --out " + q(dir), "no_step", &err) == 2);
  CHECK_THAT(err, grains_test::contains("less than one step"));
}
