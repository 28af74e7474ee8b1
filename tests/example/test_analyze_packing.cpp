// Runs examples/analyze_packing as a user would: on hand-made LAMMPS dumps whose φ (both
// definitions), z (each rule), box top and lateral gaps are known in closed form, on a packing
// written by triplet_packing (the same numbers back, to rounding), and on bad input and flags.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <string>

#include "grains_test.hpp"
#include "tool_runs.hpp"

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
    f << "ITEM: TIMESTEP\n1000\nITEM: NUMBER OF ATOMS\n216\nITEM: BOX BOUNDS ff ff ff\n-1e-6 "
         "3e-6\n-1e-6 3e-6\n"
      << "-1e-6 4e-6\nITEM: ATOMS id mol type x y z radius mass\n";
    int id = 0;
    for (int k = 0; k < 6; ++k)
      for (int j = 0; j < 6; ++j)
        for (int i = 0; i < 6; ++i) {
          ++id;
          const double shift = k == 5 ? ((i + j) % 2 ? delta : -delta) : 0.0;
          f << id << " " << id << " 1 " << (i + 0.5) * a << " " << (j + 0.5) * a << " "
            << (k + 0.5) * a + shift << " " << 0.5 * a << " 1.5e-17\n";
        }
  }
  const fs::path out = workdir / "lattice_out";
  std::string err;
  REQUIRE(analyze("--lammps-dump " + dump.string() +
                      " --walls 0,1.8e-6,0,1.8e-6,0,3e-6 --centres mass --out " + out.string(),
                  "lattice", &err) == 0);
  const auto f = read_csv(out / "final.csv");
  REQUIRE(f.rows.size() == 1);
  CHECK(std::abs(f.column("phi")[0] / (std::numbers::pi / 6.0) - 1.0) <= 1e-12);
  CHECK(f.column("z")[0] == 1256.0 / 72.0);
  CHECK(f.column("bodies")[0] == 216.0);
  CHECK(f.column("spheres")[0] == 216.0);
  // The new columns: the 64 + 8 bodies whose centres lie in the box, whole: pi/6 again. z at 0.35
  // µm (offset 0.05 µm) or 0.345 µm (ratio 1.15): the axial neighbours only, 6 for layers 1-4, 5
  // for the 8 top bodies inside. The box top, the mean of the top layer's +-delta: 5.5 a. The
  // outermost spheres touch the walls: gaps 0.
  CHECK(std::abs(f.column("phi_whole_bodies")[0] / (std::numbers::pi / 6.0) - 1.0) <= 1e-12);
  CHECK(f.column("z_offset_0.05")[0] == 424.0 / 72.0);
  CHECK(f.column("z_ratio_1.15")[0] == 424.0 / 72.0);
  CHECK(std::abs(f.column("box_top")[0] - 5.5 * a) <= 1e-12 * a);
  for (const char* gap : {"lateral_gap", "lateral_gap_x_lo", "lateral_gap_x_hi", "lateral_gap_y_lo",
                          "lateral_gap_y_hi"}) {
    INFO(gap);
    CHECK(std::abs(f.column(gap)[0]) <= 1e-12 * a);
  }
  for (const char* name : {"rdf.csv", "g6.csv", "g6_spheres.csv"}) CHECK(fs::exists(out / name));
  // The triplet shape (the default rule) does not fit single spheres: refused, naming the body.
  CHECK(analyze("--lammps-dump " + dump.string() + " --walls 0,1.8e-6,0,1.8e-6,0,3e-6 --out " +
                    out.string(),
                "lattice_shape", &err) == 2);
  CHECK(err.find("body 1 has 1 spheres, the shape 3") != std::string::npos);
}

TEST_CASE("analyze_packing reads triplet_packing's packing back to the same numbers",
          "[example][analysis]") {
  const fs::path run = workdir / "run", out = workdir / "run_out";
  fs::remove_all(run);
  // 54 triplets fallen into a bed (1.5 ms: contacts and z > 0).
  REQUIRE(run_tool(GRAINS_TRIPLET_PACKING,
                   "--cells 3,3,6 --end-time 1.5e-3 --quiet --out " + run.string(),
                   workdir / "run") == 0);
  std::string err;
  REQUIRE(analyze("--final-csv " + run.string() + " --out " + out.string(), "readback", &err) == 0);
  const auto mine = read_csv(out / "final.csv"), theirs = read_csv(run / "final.csv");
  INFO("phi " << mine.column("phi")[0] << " against " << theirs.column("phi")[0]);
  // Body centres come back from the sphere centres (shape weights): equal to rounding.
  CHECK(std::abs(mine.column("phi")[0] - theirs.column("phi")[0]) <=
        1e-12 * theirs.column("phi")[0]);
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
        if (!std::isnan(b.rows[r][c]))
          CHECK(std::abs(a.rows[r][c] - b.rows[r][c]) <= 1e-12 * std::abs(b.rows[r][c]));
  }
}

namespace {
/// A star of single spheres (r = 0.1 µm, one 0.2 µm) in walls [0, 2 µm]^3 whose counts are done by
/// hand in the test below; returns the dump's path.
fs::path star_dump() {
  fs::create_directories(workdir);
  const fs::path dump = workdir / "star.dump";
  struct S {
    double x, y, z, r;  // [µm]
  };
  const S spheres[] = {
      {1.0, 1.0, 0.5, 0.1},   // C
      {1.22, 1.0, 0.5, 0.1},  // P1: 0.22 from C
      {0.76, 1.0, 0.5, 0.1},  // P2: 0.24
      {1.0, 1.34, 0.5, 0.1},  // P3: 0.34
      {1.0, 0.64, 0.5, 0.1},  // P4: 0.36
      {0.32, 1.5, 0.5, 0.2},  // W: 0.32 from the wall x = 0
      {1.22, 1.0, 0.8, 0.1},  // O: 0.3 above P1, above the box
      {1.65, 0.3, 1.5, 0.1},  // H: high, alone
  };
  std::ofstream f(dump);
  f.precision(17);
  f << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n8\nITEM: BOX BOUNDS ff ff ff\n0 2e-6\n0 2e-6\n0 "
       "2e-6\n"
    << "ITEM: ATOMS id mol x y z radius mass\n";
  int id = 0;
  for (const S& p : spheres) {
    ++id;
    f << id << " " << id << " " << p.x * 1e-6 << " " << p.y * 1e-6 << " " << p.z * 1e-6 << " "
      << p.r * 1e-6 << " 1e-17\n";
  }
  return dump;
}
}  // namespace

TEST_CASE("analyze_packing: whole-bodies phi, z options, box top and lateral gaps counted by hand",
          "[example][analysis]") {
  // Top-layer columns of 0.4 µm (one body diameter) over [0.3, 1.7]^2 µm: C and P2 share one (top
  // 0.5 µm), P1 and O one (0.8), P3, P4, W one each (0.5), H one (1.5): box top 4.3/6 µm. In the
  // box: C, P1, P2, P3, P4, W (O and H above it). z, offset 0.15 µm (r + r + 0.15 = 0.35 µm): C has
  // P1, P2, P3 (3), P1 has C and O (2), P2 and P3 C (1 each), P4 and W none: 7/6. Offset 0.05 (0.25
  // µm): C 2, P1 1, P2 1: 4/6. Ratio 1.15 (0.23 µm): C 1, P1 1: 2/6. Walls in: W reaches x = 0
  // (0.32 < 0.2 + 0.15 µm) by the offset 0.15 only: +1. Partners in the box: P1 loses O.
  const fs::path dump = star_dump();
  const std::string in =
      "--lammps-dump " + dump.string() + " --walls 0,2e-6,0,2e-6,0,2e-6 --centres mass ";
  const auto run = [&](const std::string& flags, const std::string& tag) {
    const fs::path out = workdir / ("star_" + tag);
    std::string err;
    INFO(flags << ": " << err);
    REQUIRE(analyze(in + flags + " --out " + out.string(), "star_" + tag, &err) == 0);
    return read_csv(out / "final.csv");
  };
  const double top = 4.3 / 6.0 * 1e-6, b1 = 4.0 / 3.0 * std::numbers::pi * 1e-21, b2 = 8.0 * b1;
  const double phi_whole = (5.0 * b1 + b2) / (1.4e-6 * 1.4e-6 * (top - 0.3e-6));
  {
    const auto f = run("", "default");
    CHECK(std::abs(f.column("box_top")[0] / top - 1.0) <= 1e-12);
    CHECK(std::abs(f.column("phi_whole_bodies")[0] / phi_whole - 1.0) <= 1e-12);
    CHECK(f.column("z")[0] == 7.0 / 6.0);
    CHECK(f.column("z_offset_0.05")[0] == 4.0 / 6.0);
    CHECK(f.column("z_ratio_1.15")[0] == 2.0 / 6.0);
    CHECK(f.column("bodies")[0] == 8.0);
    CHECK(f.column("sphere_contacts")[0] == 0.0);
    // Gaps: x lo 0.32 - 0.2 (W), x hi 2 - 1.75 (H), y lo 0.3 - 0.1 (H), y hi 2 - 1.7 (W) µm.
    const double tol = 1e-12 * 1e-6;
    CHECK(std::abs(f.column("lateral_gap_x_lo")[0] - 0.12e-6) <= tol);
    CHECK(std::abs(f.column("lateral_gap_x_hi")[0] - 0.25e-6) <= tol);
    CHECK(std::abs(f.column("lateral_gap_y_lo")[0] - 0.2e-6) <= tol);
    CHECK(std::abs(f.column("lateral_gap_y_hi")[0] - 0.3e-6) <= tol);
    CHECK(f.column("lateral_gap")[0] == f.column("lateral_gap_x_lo")[0]);
  }
  {
    const auto f = run("--wall-partners in", "walls");
    CHECK(f.column("z")[0] == 8.0 / 6.0);
    CHECK(f.column("z_offset_0.05")[0] == 4.0 / 6.0);
    CHECK(f.column("z_ratio_1.15")[0] == 2.0 / 6.0);
  }
  CHECK(run("--partners in-box", "in_box").column("z")[0] == 1.0);
  CHECK(run("--wall-partners in --partners in-box", "walls_in_box").column("z")[0] == 7.0 / 6.0);
  CHECK(run("--contact-offset 5e-8", "offset").column("z")[0] == 4.0 / 6.0);
  CHECK(run("--contact-ratio 1.15", "ratio").column("z")[0] == 2.0 / 6.0);
  CHECK(run("--contact-ratio 1.75", "ratio_175").column("z")[0] ==
        7.0 / 6.0);  // 0.35 µm, as the offset
  {
    // --phi-definition changes the summary's phi only; the columns stay; the config repeats it.
    const auto f = run("--phi-definition whole-bodies --contact-ratio 1.15", "whole");
    CHECK(std::abs(f.column("phi_whole_bodies")[0] / phi_whole - 1.0) <= 1e-12);
    const auto again =
        run("--config " + (workdir / "star_whole" / "config.toml").string(), "whole_again");
    CHECK(again.rows == f.rows);
    std::ifstream cfg(workdir / "star_whole" / "config.toml");
    const std::string text((std::istreambuf_iterator<char>(cfg)), std::istreambuf_iterator<char>());
    CHECK(text.find("phi-definition = \"whole-bodies\"") != std::string::npos);
    CHECK(text.find("contact-ratio = 1.1499999999999999") != std::string::npos);
  }
}

TEST_CASE("analyze_packing refuses bad measure flags, naming the flag", "[example][analysis]") {
  const fs::path dump = star_dump();
  const std::string in = "--lammps-dump " + dump.string() +
                         " --walls 0,2e-6,0,2e-6,0,2e-6 --centres mass --out " +
                         (workdir / "star_bad").string() + " ";
  const struct {
    const char* flags;
    const char* message;
  } cases[] = {
      {"--phi-definition exact-ish", "--phi-definition: exact-ish not in {exact,whole-bodies}"},
      {"--contact-offset -1e-7", "--contact-offset: must be >= 0, got -1e-07"},
      {"--contact-offset nan", "--contact-offset: needs a finite number"},
      {"--contact-ratio 0.9", "--contact-ratio: must be in [1, 2], got 0.9"},
      {"--contact-ratio 2.5", "--contact-ratio: must be in [1, 2], got 2.5"},
      {"--contact-offset 1e-7 --contact-ratio 1.1", "--contact-offset excludes --contact-ratio"},
      {"--wall-partners yes", "--wall-partners: yes not in {in,out}"},
      {"--partners box", "--partners: box not in {anywhere,in-box}"},
      {"--contact-offset 5e-7",
       "--contact-offset = 5e-07 m is more than the largest sphere diameter, 4e-07 m"},
  };
  for (const auto& c : cases) {
    std::string err;
    INFO(c.flags << " -> " << err);
    CHECK(analyze(in + c.flags, "bad_flag", &err) == 2);
    CHECK(err.find(c.message) != std::string::npos);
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
  std::ofstream(bad)
      << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n"
      << "ITEM: ATOMS id type x y z radius\n1 1 0.5 0.5 0.5 0.1\n";
  CHECK(analyze("--lammps-dump " + bad.string() + " --walls 0,1,0,1,0,1 --out " +
                    (workdir / "bad_out").string(),
                "no_mol", &err) == 2);
  CHECK(err.find("line 9: the ATOMS columns lack mol") != std::string::npos);
  CHECK(analyze("--lammps-dump " + (workdir / "missing.dump").string() +
                    " --walls 0,1,0,1,0,1 --out " + (workdir / "bad_out").string(),
                "missing", &err) == 2);
  CHECK(err.find("cannot open") != std::string::npos);
}
