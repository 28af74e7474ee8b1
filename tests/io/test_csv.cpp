// CSV writer: header, exact 17-digit round trip, formats of the analysis files, bad input.
#include <sys/stat.h>
#include <sys/sysmacros.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <grains/io/analysis_csv.hpp>
#include <grains/io/csv.hpp>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "grains_test.hpp"

namespace file_test_csv {

namespace {
std::vector<std::string> lines_of(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}
std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string cell; std::getline(ss, cell, ',');) out.push_back(cell);
  return out;
}
std::filesystem::path temp_dir() {
  // Relative to the working directory: CTest runs each test in the build tree.
  const std::filesystem::path d = "grains_test_csv_out";
  std::filesystem::create_directories(d);
  return d;
}
}  // namespace

TEST_CASE("CSV rows round-trip every double exactly", "[io][csv]") {
  const auto dir = temp_dir();
  const std::vector<double> values{
      0.1, 1.0 / 3.0, 6.02214076e23, -2.5e-21, 5e-324, std::numeric_limits<double>::max(), 0.0};
  {
    grains::io::CsvWriter w(dir / "a.csv", {"v", "twice"});
    for (double v : values) w.row({v, 2 * v});
    w.close();
  }
  const auto lines = lines_of(dir / "a.csv");
  REQUIRE(lines.size() == values.size() + 1);
  CHECK(lines[0] == "v,twice");
  for (std::size_t i = 0; i < values.size(); ++i) {
    const auto cells = split(lines[i + 1]);
    REQUIRE(cells.size() == 2);
    CHECK(std::strtod(cells[0].c_str(), nullptr) == values[i]);
    CHECK(std::strtod(cells[1].c_str(), nullptr) == 2 * values[i]);
  }
  CHECK(grains::io::format_double(std::nan("")) == "nan");
  std::filesystem::remove_all(dir);
}

TEST_CASE("analysis CSV formats carry the documented columns", "[io][csv]") {
  const auto dir = temp_dir();
  {
    grains::io::SeriesCsv series(dir / "series.csv", {"wall_time"});
    const std::vector<double> extra{1.5};
    series.write({.t = 1e-6,
                  .phi = 0.5,
                  .z = 9.0,
                  .K_over_U = 1e-3,
                  .kinetic = 1e-20,
                  .potential = 1e-17,
                  .dissipated = 2e-18},
                 extra);
  }
  auto lines = lines_of(dir / "series.csv");
  REQUIRE(lines.size() == 2);
  CHECK(lines[0] == "t,phi,z,K_over_U,kinetic,potential,dissipated,wall_time");
  CHECK(split(lines[1]).size() == 8);
  CHECK(std::strtod(split(lines[1])[3].c_str(), nullptr) == 1e-3);

  grains::analysis::Histogram h(0.0, 4.0, 2);
  h.add(1.0);
  h.add(3.0, 2.0);
  grains::io::write_histogram(dir / "zeta_n.csv", h);
  lines = lines_of(dir / "zeta_n.csv");
  REQUIRE(lines.size() == 3);
  CHECK(lines[0] == "bin_lo,bin_hi,bin_center,count,density");
  CHECK(lines[2] == "2,4,3,2,0.33333333333333331");

  grains::SphereArrays s;
  s.resize(1);
  s.x[0] = 1e-6;
  s.radius[0] = 0.2e-6;
  s.owner[0] = 0;
  grains::io::write_spheres(dir / "final_spheres.csv", s);
  lines = lines_of(dir / "final_spheres.csv");
  CHECK(lines[0] == "x,y,z,r,id");
  CHECK(lines[1] == "9.9999999999999995e-07,0,0,1.9999999999999999e-07,0");
  std::filesystem::remove_all(dir);
}

TEST_CASE("CSV writer refuses bad input", "[io][csv]") {
  const auto dir = temp_dir();
  CHECK_THROWS_WITH(grains::io::CsvWriter(dir / "b.csv", {"a,b"}), grains_test::contains("comma"));
  grains::io::CsvWriter w(dir / "c.csv", {"a", "b"});
  CHECK_THROWS_WITH(w.row({1.0}), grains_test::contains("a row of 1 values for 2 columns"));
  CHECK_THROWS_WITH(grains::io::CsvWriter(dir / "missing" / "d.csv", {"a"}),
                    grains_test::contains("cannot open"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a CSV table written to a full disk fails at its close, not silently",
          "[io][csv][reliability]") {
  // A device like /dev/full (made here: a regression that renamed over it would replace the
  // system's /dev/full when the tests run as root) accepts the open and fails every write: the
  // table is written at its close, which must report it (was: write_spheres, write_histogram,
  // final.csv said nothing).
  const auto dir = temp_dir();
  const std::filesystem::path full = std::filesystem::absolute(dir / "full");
  if (::mknod(full.c_str(), S_IFCHR | 0666, makedev(1, 7)) != 0) {
    WARN("cannot make a full device here (" << std::strerror(errno) << "): not checked");
    std::filesystem::remove_all(dir);
    return;
  }
  {
    grains::io::CsvWriter w(full, {"a", "b"});
    w.row({1.0, 2.0});
    CHECK_THROWS_WITH(w.close(), grains_test::contains("full' failed") &&
                                     grains_test::contains(std::strerror(ENOSPC)));
  }
  grains::SphereArrays s;
  s.x = {0.0};
  s.y = {0.0};
  s.z = {0.0};
  s.radius = {1e-7};
  s.owner = {0};
  CHECK_THROWS_WITH(grains::io::write_spheres(full, s), grains_test::contains("failed"));
  const std::vector<double> r{1.0, 2.0};
  CHECK_THROWS_WITH(grains::io::write_columns(full, {"r", "g"}, {r, r}),
                    grains_test::contains("failed"));
  CHECK(std::filesystem::is_character_file(std::filesystem::symlink_status(full)));
  // The same table on a writable disk closes cleanly.
  grains::io::CsvWriter ok(dir / "ok.csv", {"a"});
  ok.row({1.0});
  CHECK_NOTHROW(ok.close());
  CHECK(lines_of(dir / "ok.csv").size() == 2);
  std::filesystem::remove_all(dir);
}

}  // namespace file_test_csv
