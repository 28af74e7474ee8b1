// Runs examples/analyze_packing as a user would: on a hand-made LAMMPS dump whose φ and z are
// known in closed form, on a packing written by triplet_packing (the same numbers back, to
// rounding), and on bad input.
#include "grains_test.hpp"
#include "tool_runs.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

namespace fs = std::filesystem;
using grains_test::read_csv;
using grains_test::run_tool;

namespace {
const fs::path workdir = fs::path(GRAINS_EXAMPLE_WORKDIR) / "analyze_packing";

int analyze(const std::string& args, const std::string& tag, std::string* err = nullptr) {
  return run_tool(GRAINS_ANALYZE_PACKING, args, workdir / tag, err);
}
}  // namespace

TEST_CASE("analyze_packing: a simple cubic lattice gives phi = pi/6 and the z counted by hand",
          "[example][analysis]") {
  // 6 x 6 x 6 single spheres (one per mol) of radius a/2 on a simple cubic lattice of spacing
  // a = 0.3 µm in walls [0, 6a]^2 x [0, 10a]; the top layer alternates +-delta = 0.01 a
  // (checkerboard), so that the virtual box's top (the mean top-layer height, 5.5 a) cuts each pair
  // of top spheres into one ball and holds the lower half of them strictly. Virtual box: a inside
  // the walls, [a, 5a]^2 x [a, 5.5a] = 72 a^3, holding 64 whole balls and 16 cut ones worth 8:
  // phi = 72 (pi/6) a^3 / 72 a^3 = pi/6. z (touching gap 2r + 0.15 µm = 0.45 µm: axial 0.3 and
  // face-diagonal 0.424 µm neighbours count, body diagonals 0.52 µm do not): the 64 bodies of
  // layers 1-4 have 6 + 12 = 18 partners, the 8 top bodies inside 1 + 4 + 4 + 4 = 13 (none above).
  const double a = 0.3e-6, delta = 0.01 * a;
  fs::create_directories(workdir);
  const fs::path dump = workdir / "lattice.dump";
  {
    std::ofstream f(dump);
    f.precision(17);
    // A first snapshot that must be skipped (only the last is read).
    f << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"
      << "ITEM: ATOMS id mol type x y z radius mass\n1 1 1 0.5 0.5 0.5 0.1 1\n";
    f << "ITEM: TIMESTEP\n1000\nITEM: NUMBER OF ATOMS\n216\nITEM: BOX BOUNDS ff ff ff\n-1e-6 3e-6\n-1e-6 3e-6\n"
      << "-1e-6 4e-6\nITEM: ATOMS id mol type x y z radius mass\n";
    int id = 0;
    for (int k = 0; k < 6; ++k)
      for (int j = 0; j < 6; ++j)
        for (int i = 0; i < 6; ++i) {
          ++id;
          const double shift = k == 5 ? ((i + j) % 2 ? delta : -delta) : 0.0;
          f << id << " " << id << " 1 " << (i + 0.5) * a << " " << (j + 0.5) * a << " " << (k + 0.5) * a + shift
            << " " << 0.5 * a << " 1.5e-17\n";
        }
  }
  const fs::path out = workdir / "lattice_out";
  std::string err;
  REQUIRE(analyze("--lammps-dump " + dump.string() + " --walls 0,1.8e-6,0,1.8e-6,0,3e-6 --centres mass --out " +
                      out.string(),
                  "lattice", &err) == 0);
  const auto f = read_csv(out / "final.csv");
  REQUIRE(f.rows.size() == 1);
  CHECK(std::abs(f.column("phi")[0] / (std::numbers::pi / 6.0) - 1.0) <= 1e-12);
  CHECK(f.column("z")[0] == 1256.0 / 72.0);
  CHECK(f.column("bodies")[0] == 216.0);
  CHECK(f.column("spheres")[0] == 216.0);
  for (const char* name : {"rdf.csv", "g6.csv", "g6_spheres.csv"}) CHECK(fs::exists(out / name));
  // The triplet shape (the default rule) does not fit single spheres: refused, naming the body.
  CHECK(analyze("--lammps-dump " + dump.string() + " --walls 0,1.8e-6,0,1.8e-6,0,3e-6 --out " + out.string(),
                "lattice_shape", &err) == 2);
  CHECK(err.find("body 1 has 1 spheres, the shape 3") != std::string::npos);
}

TEST_CASE("analyze_packing reads triplet_packing's packing back to the same numbers", "[example][analysis]") {
  const fs::path run = workdir / "run", out = workdir / "run_out";
  fs::remove_all(run);
  // 54 triplets fallen into a bed (1.5 ms: contacts and z > 0).
  REQUIRE(run_tool(GRAINS_TRIPLET_PACKING, "--cells 3,3,6 --end-time 1.5e-3 --quiet --out " + run.string(),
                   workdir / "run") == 0);
  std::string err;
  REQUIRE(analyze("--final-csv " + run.string() + " --out " + out.string(), "readback", &err) == 0);
  const auto mine = read_csv(out / "final.csv"), theirs = read_csv(run / "final.csv");
  INFO("phi " << mine.column("phi")[0] << " against " << theirs.column("phi")[0]);
  // Body centres come back from the sphere centres (shape weights): equal to rounding.
  CHECK(std::abs(mine.column("phi")[0] - theirs.column("phi")[0]) <= 1e-12 * theirs.column("phi")[0]);
  CHECK(mine.column("z")[0] == theirs.column("z")[0]);
  CHECK(theirs.column("z")[0] > 0.0);
  CHECK(mine.column("bodies")[0] == 54.0);
  CHECK(mine.column("sphere_contacts")[0] > 0.0);
  // g(r) and G6 of the sphere centres: the same pair counts; the values to rounding (their
  // normalising region's top is the mean top-layer height of the body centres).
  for (const char* name : {"rdf.csv", "g6_spheres.csv"}) {
    INFO(name);
    const auto a = read_csv(out / name), b = read_csv(run / name);
    REQUIRE(a.header == b.header);
    REQUIRE(a.rows.size() == b.rows.size());
    CHECK(a.column("pairs") == b.column("pairs"));
    for (std::size_t r = 0; r < a.rows.size(); ++r)
      for (std::size_t c = 0; c < a.header.size(); ++c)
        if (!std::isnan(b.rows[r][c])) CHECK(std::abs(a.rows[r][c] - b.rows[r][c]) <= 1e-12 * std::abs(b.rows[r][c]));
  }
}

TEST_CASE("analyze_packing refuses bad input with one message", "[example][analysis]") {
  std::string err;
  CHECK(analyze("--lammps-dump x.dump --out o", "no_walls", &err) == 2);
  CHECK(err.find("--lammps-dump requires --walls") != std::string::npos);
  CHECK(analyze("--walls 0,1,0,1,1,0 --lammps-dump x.dump --out o", "bad_walls", &err) == 2);
  CHECK(err.find("z range must have lo < hi") != std::string::npos);
  const fs::path bad = workdir / "bad.dump";
  fs::create_directories(workdir);
  std::ofstream(bad) << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n"
                     << "ITEM: ATOMS id type x y z radius\n1 1 0.5 0.5 0.5 0.1\n";
  CHECK(analyze("--lammps-dump " + bad.string() + " --walls 0,1,0,1,0,1 --out " + (workdir / "bad_out").string(),
                "no_mol", &err) == 2);
  CHECK(err.find("line 9: the ATOMS columns lack mol") != std::string::npos);
  CHECK(analyze("--lammps-dump " + (workdir / "missing.dump").string() + " --walls 0,1,0,1,0,1 --out " +
                    (workdir / "bad_out").string(),
                "missing", &err) == 2);
  CHECK(err.find("cannot open") != std::string::npos);
}
