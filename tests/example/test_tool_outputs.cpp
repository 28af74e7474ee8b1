// What collision and rotation_trajectory write and refuse (docs/reliability.md): --trace writes
// only a regular file (a link's target, a device or FIFO in place, a folder refused); a full
// standard output names the system's reason; no result that is not a number with exit 0; an
// input that puts a step limit beyond double range is refused naming that input.
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "special_files.hpp"
#include "tool_runs.hpp"

namespace tool_outputs_test {
namespace fs = std::filesystem;
using grains_test::read_fifo_while;
const fs::path outputs_dir = fs::path(GRAINS_EXAMPLE_WORKDIR) / "tool_outputs";
const std::string rotation_exe = std::string("\"") + GRAINS_ROTATION_TRAJECTORY + "\"";

fs::path fresh(const std::string& name) {
  const fs::path d = outputs_dir / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
int collision(const std::string& args, const std::string& log, std::string* err = nullptr) {
  return grains_test::run_tool(GRAINS_COLLISION, args, outputs_dir / log, err);
}
}  // namespace tool_outputs_test

using namespace tool_outputs_test;

TEST_CASE("collision --trace replaces only a regular file", "[example][reliability]") {
  const fs::path d = fresh("trace");
  std::string err;
  // A link: its target gets the trace, the link stays (was: replaced by a regular file).
  std::ofstream(d / "target.csv") << "old\n";
  fs::create_symlink("target.csv", d / "link.csv");
  REQUIRE(collision("--restitution 0.5 --trace \"" + (d / "link.csv").string() + "\"", "trace_link",
                    &err) == 0);
  CHECK(fs::is_symlink(d / "link.csv"));
  CHECK(grains_test::slurp(d / "target.csv").rfind("t,overlap,vn,fn\n", 0) == 0);
  // A character device (like /dev/null, made here): written in place, still the device.
  const fs::path dev = d / "null";
  if (::mknod(dev.c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0) {
    REQUIRE(collision("--restitution 0.5 --trace \"" + dev.string() + "\"", "trace_device", &err) ==
            0);
    CHECK(fs::is_character_file(fs::symlink_status(dev)));  // was: a regular file
    CHECK_FALSE(fs::exists(d / "null.tmp"));
    // A full one (like /dev/full): exit 1 with the system's reason.
    const fs::path full = d / "full";
    REQUIRE(::mknod(full.c_str(), S_IFCHR | 0666, makedev(1, 7)) == 0);
    CHECK(collision("--restitution 0.5 --trace \"" + full.string() + "\"", "trace_full", &err) ==
          1);
    CHECK_THAT(err, grains_test::contains(std::strerror(ENOSPC)));
    CHECK(fs::is_character_file(fs::symlink_status(full)));
  } else {
    WARN("mknod is not permitted here (" << std::strerror(errno)
                                         << "): the device cases are not checked");
  }
  // A FIFO: written in place for its reader.
  const fs::path fifo = d / "pipe";
  REQUIRE(::mkfifo(fifo.c_str(), 0666) == 0);
  int rc = -1;
  const std::string got = read_fifo_while(fifo, [&] {
    rc = collision("--restitution 0.5 --trace \"" + fifo.string() + "\"", "trace_fifo", &err);
  });
  CHECK(rc == 0);
  CHECK(got.rfind("t,overlap,vn,fn\n", 0) == 0);
  CHECK(fs::is_fifo(fs::symlink_status(fifo)));
  // A folder: refused before the run, exit 2.
  fs::create_directories(d / "folder");
  CHECK(collision("--restitution 0.5 --trace \"" + (d / "folder").string() + "\"", "trace_folder",
                  &err) == 2);
  CHECK_THAT(err, grains_test::contains("--trace: cannot write"));
  CHECK_THAT(err, grains_test::contains("a folder"));
  CHECK(fs::is_directory(d / "folder"));
}

TEST_CASE("a full standard output names the system's reason", "[example][reliability]") {
  fs::create_directories(outputs_dir);
  const std::string log = (outputs_dir / "stdout_full.stderr").string();
  // (was: "(stream error)": errno was reset after the failed flush)
  for (const std::string& run :
       {std::string("\"") + GRAINS_COLLISION + "\" --restitution 0.5",
        rotation_exe +
            " --scheme iqa --inertia 1,2,3 --omega 0,0,1 --dt 0.01 --steps 10 --every 1"}) {
    const int status = std::system((run + " > /dev/full 2> \"" + log + "\"").c_str());
    CHECK(WEXITSTATUS(status) == 1);
    const std::string err = grains_test::slurp(log);
    CHECK_THAT(
        err, grains_test::contains("writing the standard output failed (No space left on device)"));
  }
}

TEST_CASE("collision: no overlap ratio that lets the centres pass, no result that is not a number",
          "[example][reliability]") {
  std::string err;
  // Was: exit 0, "restitution: normal -nan", overlap 3.99 R*, verdict "safe".
  CHECK(collision("--restitution 0.5 --speed 1000 --max-overlap-ratio 100", "ratio_100", &err) ==
        2);
  CHECK_THAT(err, grains_test::contains("--max-overlap-ratio: must be in (0, 1)"));
  CHECK(collision("--restitution 0.5 --max-overlap-ratio 1", "ratio_1", &err) == 2);
  CHECK(collision("--restitution 0.5 --speed 10 --max-overlap-ratio 0.5", "ratio_half", &err) == 0);
  CHECK(grains_test::slurp(outputs_dir / "ratio_half.stdout").find("nan") == std::string::npos);
  // A step limit below the smallest normal double is no step (was: exit 3, "use dt <= 9.848e-319
  // s").
  CHECK(collision("--gamma-n 1e300 --dt 1e-12", "gamma_huge", &err) == 2);
  CHECK_THAT(err, grains_test::contains("below the smallest normal double"));
  CHECK_THAT(err, grains_test::contains("gamma_n = 1e+300 s"));
  CHECK(err.find("use dt") == std::string::npos);
}

TEST_CASE(
    "rotation_trajectory blames the input at fault, and stops at a state that is not a number",
    "[example][reliability]") {
  fs::create_directories(outputs_dir);
  std::string err;
  const std::string base = "--scheme iqa --dt 0.01 --steps 3 --every 1 ";
  // Was: "--dt: unsafe time step ... use dt <= 0 s".
  CHECK(grains_test::run_tool(GRAINS_ROTATION_TRAJECTORY,
                              base + "--inertia 1,2,3 --omega 1e300,0,0",
                              outputs_dir / "omega_huge", &err) == 2);
  CHECK_THAT(err, grains_test::contains("--omega: |omega| = 1e+300 rad/s"));
  CHECK_THAT(err, grains_test::contains("give |omega| <= 1e+150 rad/s"));
  CHECK(err.find("--dt") == std::string::npos);
  CHECK(grains_test::run_tool(GRAINS_ROTATION_TRAJECTORY,
                              base + "--inertia 1e300,1,1e-300 --omega 1,0,0",
                              outputs_dir / "inertia_spread", &err) == 2);
  CHECK_THAT(err,
             grains_test::contains("--inertia: the principal moments 1e+300, 1, 1e-300 kg m^2"));
  CHECK(err.find("--dt") == std::string::npos);
  for (const char* scheme : {"iqa3", "nosquish", "fincham", "euler"}) {
    CHECK(grains_test::run_tool(
              GRAINS_ROTATION_TRAJECTORY,
              std::string("--scheme ") + scheme +
                  " --dt 0.01 --steps 3 --every 1 --inertia 1,2,3 --omega 0,1e200,0",
              outputs_dir / "omega_huge_scheme", &err) == 2);
    CHECK_THAT(err, grains_test::contains("--omega:"));
  }
  // The step limit still names --dt where the step is the fault.
  CHECK(grains_test::run_tool(GRAINS_ROTATION_TRAJECTORY, base + "--inertia 1,2,3 --omega 1e3,0,0",
                              outputs_dir / "dt_unsafe", &err) == 2);
  CHECK_THAT(err, grains_test::contains("--dt: unsafe time step"));
  // A torque that overflows the state: exit 3 at its step, no row of nan (was: rows of -nan, exit
  // 0).
  CHECK(grains_test::run_tool(
            GRAINS_ROTATION_TRAJECTORY,
            base + "--inertia 1,2,3 --omega 0,0,1 --dipole 1e200,0,0 --field 0,1e200,0",
            outputs_dir / "torque_huge", &err) == 3);
  CHECK_THAT(err, grains_test::contains("step 1 (t = 0.01 s): the state is not finite"));
  CHECK(grains_test::slurp(outputs_dir / "torque_huge.stdout").find("nan") == std::string::npos);
}
