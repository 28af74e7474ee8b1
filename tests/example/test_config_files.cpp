// --config files are strict, for all four tools (examples/common/command_line.hpp): a repeated
// key, a malformed line, a [section], `==`, an unclosed quote or list, a line without `=` are each
// refused with exit 2 and one line `TOOL: --config FILE:LINE: ...`; what the tools write
// themselves (config_text) is read back, strings with quotes, commas and spaces included.
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "tool_runs.hpp"

namespace config_files_test {
namespace fs = std::filesystem;
const fs::path config_dir = fs::path(GRAINS_EXAMPLE_WORKDIR) / "config_files";

struct Tool {
  const char* name;
  const char* exe;
  const char* first_line;  ///< a valid line of the tool's configuration
};
const Tool tools[] = {{"collision", GRAINS_COLLISION, "restitution = 0.5"},
                      {"rotation_trajectory", GRAINS_ROTATION_TRAJECTORY, "scheme = \"iqa\""},
                      {"triplet_packing", GRAINS_TRIPLET_PACKING, "cells = [2, 2, 2]"},
                      {"analyze_packing", GRAINS_ANALYZE_PACKING, "centres = \"mass\""}};

/// Each fault as a second line after the tool's valid first line, and a word of its message.
const std::pair<std::string, std::string> faults[] = {
    {"@FIRST@", "given twice (first at line 2"},  // the first line repeated
    {"speed = [4, 4", "not closed on its line"},
    {"[section]", "[section]"},
    {"friction == 0.9", "'=='"},
    {"out = \"unclosed", "unclosed quote"},
    {"friction", "no '='"},
    {"Friction = 0.9", "is not a key"},
    {"friction = 0.9 0.8", "after the value"},
    {"out = \"a\\tb\"", "an escape other than"},
    {"config = \"other.toml\"", "is not read from a configuration file"},
};
}  // namespace config_files_test

using namespace config_files_test;

TEST_CASE("every tool refuses a malformed --config file, naming the file and the line",
          "[example][config]") {
  fs::create_directories(config_dir);
  for (const Tool& tool : tools) {
    int k = 0;
    for (const auto& [fault, word] : faults) {
      const std::string second = fault == "@FIRST@" ? tool.first_line : fault;
      const fs::path file =
          config_dir / (std::string(tool.name) + "_" + std::to_string(k) + ".toml");
      std::ofstream(file) << "# a comment\n" << tool.first_line << "\n\n" << second << "\n";
      std::string err;
      const int rc = grains_test::run_tool(
          tool.exe, "--config \"" + file.string() + "\"",
          config_dir / (std::string(tool.name) + "_" + std::to_string(k++)), &err);
      INFO(tool.name << " with the line '" << second << "': " << err);
      CHECK(rc == 2);
      CHECK_THAT(err, grains_test::contains(std::string(tool.name) + ": --config " + file.string() +
                                            ":4: "));
      CHECK_THAT(err, grains_test::contains(word));
      CHECK(std::count(err.begin(), err.end(), '\n') == 1);
    }
  }
}

TEST_CASE("a --config file's strings, lists and comments are read as written",
          "[example][config]") {
  fs::create_directories(config_dir);
  // A trace name with a quote, a comma and a space, escaped as toml_string writes it; a trailing
  // comment; a flag as `true`. Same JSON as the command line gives.
  const fs::path trace = config_dir / "a b,c\"d.csv";
  fs::remove(trace);
  const fs::path file = config_dir / "collision_ok.toml";
  std::ofstream(file)
      << "# written by hand\nrestitution = 0.7  # a comment\nangle = 30\njson = true\n"
      << "trace = \"" << (config_dir / "a b,c\\\"d.csv").string() << "\"\n";
  std::string err;
  REQUIRE(grains_test::run_tool(GRAINS_COLLISION, "--config \"" + file.string() + "\"",
                                config_dir / "collision_ok", &err) == 0);
  CHECK(fs::is_regular_file(trace));
  REQUIRE(grains_test::run_tool(GRAINS_COLLISION, "--restitution 0.7 --angle 30 --json",
                                config_dir / "collision_flags", &err) == 0);
  CHECK(grains_test::slurp(config_dir / "collision_ok.stdout") ==
        grains_test::slurp(config_dir / "collision_flags.stdout"));
  // A list flag from a file: rotation_trajectory's vectors.
  const fs::path rot = config_dir / "rotation_ok.toml";
  std::ofstream(rot) << "scheme = \"iqa\"\ninertia = [1, 2, 3]\nomega = [0, 0, 1]\ndt = "
                        "0.01\nsteps = 100\nevery = 100\n";
  REQUIRE(grains_test::run_tool(GRAINS_ROTATION_TRAJECTORY, "--config \"" + rot.string() + "\"",
                                config_dir / "rotation_ok", &err) == 0);
  CHECK_THAT(grains_test::slurp(config_dir / "rotation_ok.stdout"),
             grains_test::contains("0,1,0,0,0,0,0,1,1.5\n"));
}

TEST_CASE("triplet_packing and analyze_packing read back the config.toml they write",
          "[example][config]") {
  fs::create_directories(config_dir);
  // An --out with a space and a comma: written quoted, read back whole.
  const fs::path a = config_dir / "run a,1", b = config_dir / "run b";
  fs::remove_all(a);
  fs::remove_all(b);
  std::string err;
  REQUIRE(
      grains_test::run_tool(GRAINS_TRIPLET_PACKING,
                            "--cells 2,2,2 --end-time 2e-6 --quiet --out \"" + a.string() + "\"",
                            config_dir / "tp_a", &err) == 0);
  const std::string config = grains_test::slurp(a / "config.toml");
  REQUIRE(grains_test::run_tool(
              GRAINS_TRIPLET_PACKING,
              "--config \"" + (a / "config.toml").string() + "\" --out \"" + b.string() + "\"",
              config_dir / "tp_b", &err) == 0);
  CHECK(grains_test::slurp(a / "final_spheres.csv") == grains_test::slurp(b / "final_spheres.csv"));
  // The file itself names its own --out: a run from it alone writes there again.
  fs::remove_all(a);
  REQUIRE(grains_test::run_tool(
              GRAINS_TRIPLET_PACKING,
              "--config \"" + (b / "config.toml").string() + "\" --out \"" + a.string() + "\"",
              config_dir / "tp_c", &err) == 0);
  CHECK(grains_test::slurp(a / "config.toml") == config);
  // analyze_packing on that run, then from its own config.toml.
  const fs::path c = config_dir / "analysis c", d = config_dir / "analysis d";
  REQUIRE(grains_test::run_tool(GRAINS_ANALYZE_PACKING,
                                "--final-csv \"" + a.string() + "\" --out \"" + c.string() + "\"",
                                config_dir / "ap_c", &err) == 0);
  REQUIRE(grains_test::run_tool(
              GRAINS_ANALYZE_PACKING,
              "--config \"" + (c / "config.toml").string() + "\" --out \"" + d.string() + "\"",
              config_dir / "ap_d", &err) == 0);
  CHECK(grains_test::slurp(c / "final.csv") == grains_test::slurp(d / "final.csv"));
}
