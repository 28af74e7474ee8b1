// analyze_packing: grains' structure analysis of a packing made elsewhere (a LAMMPS dump) or by
// triplet_packing (its final_spheres.csv), with the packing example's definitions
// (examples/triplet_packing/structure.hpp; docs/analysis.md): φ and z in the virtual box 0.3 µm
// inside the walls and below the top layer, the sphere-contact count, g(r), G6 of the body
// centres and of the sphere centres in the bulk, the lateral gaps to the side walls; φ and z by the
// definitions the flags choose (--phi-definition, --contact-offset or --contact-ratio,
// --wall-partners, --partners; structure.hpp). Writes DIR/final.csv (columns named as the
// example's), rdf.csv, g6.csv, g6_spheres.csv.
// Exit codes: 0 done; 1 an output that cannot be written; 2 bad flags or an input that cannot be
// read.
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <grains/analysis/coordination.hpp>
#include <grains/analysis/external_packing.hpp>
#include <grains/io/csv.hpp>
#include <grains/io/lammps_dump.hpp>
#include <grains/io/safe_output.hpp>
#include <grains/shapes/sigma2v_triplet.hpp>
#include <iostream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "../common/command_line.hpp"
#include "../triplet_packing/structure.hpp"

namespace fs = std::filesystem;

namespace {

constexpr const char* program = "analyze_packing";
constexpr double cell_edge = 0.8e-6;  ///< triplet_packing's cell edge [m]: box = cells x edge

constexpr const char* description =
    R"(analyze_packing: grains' structure analysis of a packing of Σ2v(2π/3) triplets made by LAMMPS (a
text dump) or by triplet_packing, with the packing example's definitions (docs/analysis.md).
Give one input: --lammps-dump FILE --walls XLO,XHI,YLO,YHI,ZLO,ZHI, or --final-csv DIR; and --out DIR.)";

constexpr const char* footer =
    R"(Writes DIR/final.csv (phi, z, sphere_contacts, bodies, spheres, phi_whole_bodies, z_offset_0.05,
z_ratio_1.15, box_top, lateral_gap, lateral_gap_x_lo, lateral_gap_x_hi, lateral_gap_y_lo,
lateral_gap_y_hi; phi is the exact one whatever --phi-definition says, z by the chosen rule, the two
fixed alternatives with the chosen walls and partners), rdf.csv, g6.csv, g6_spheres.csv (formats in
docs/outputs.md) and config.toml (this run's flags, for --config). ζ needs forces, which neither
input has: not written.
Exit codes: 0 done, 1 an output that cannot be written, 2 bad flags or an input that cannot be read.)";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Options {
  std::optional<std::string> dump, final_dir, out;
  std::optional<std::array<double, 6>> walls;
  std::string centres = "shape";
  double length_unit = 1.0;
  packing::MeasureFlags measure;  ///< how φ and z are counted
};

/// The command line into o; an exit code when the tool stops here.
std::optional<int> parse(int argc, char** argv, Options& o) {
  using namespace grains_tools;
  CommandLine cli(program, description, footer);
  auto* dump = cli.text(
      "--lammps-dump", o.dump,
      "a LAMMPS `dump custom` text file; its last snapshot is read. Columns: id mol x y z (or xu "
      "yu zu) radius (or diameter), mass optional; one body per mol. Dump with `dump_modify ID "
      "format float %.17g`: the default 6 digits round away the overlaps of a bed at rest, and "
      "sphere_contacts with them.",
      "FILE");
  auto* walls = cli.numbers(
      "--walls", 6,
      [&o](const std::vector<double>& w) {
        for (std::size_t a = 0; a < 3; ++a)
          if (!(w[2 * a] < w[2 * a + 1]))
            throw CLI::ValidationError("--walls",
                                       std::string("the ") + "xyz"[a] + " range must have lo < hi");
        o.walls = std::array<double, 6>{w[0], w[1], w[2], w[3], w[4], w[5]};
      },
      "the container's walls [m], needed with --lammps-dump: the dump's box is the simulation box, "
      "which may lie "
      "outside the walls (LAMMPS walls are fixes, not the box). The floor is ZLO.",
      "XLO,XHI,YLO,YHI,ZLO,ZHI");
  auto* final_csv =
      cli.text("--final-csv", o.final_dir,
               "a triplet_packing output folder: DIR/final_spheres.csv, and the walls from "
               "DIR/config.toml (cells, box = 0.8 µm x cells) unless --walls is given",
               "DIR");
  cli.text("--centres", o.centres,
           "how body centres of mass are found: shape (the paper's triplet, exact; the default) or "
           "mass "
           "(mass-weighted sphere centres, needs a mass column)",
           "RULE")
      ->check(CLI::IsMember({"shape", "mass"}));
  cli.number("--length-unit", o.length_unit,
             "metres per length unit of the dump (default 1: LAMMPS units si)", positive());
  packing::add_measure_flags(cli, o.measure);
  cli.text("--out", o.out, "output folder (created)", "DIR")->required();
  dump->excludes(final_csv);
  dump->needs(walls);
  if (auto rc = cli.parse(argc, argv)) return rc;
  if (o.out && o.out->empty()) throw UsageError("--out needs a folder name");
  if (!o.dump && !o.final_dir)
    throw UsageError("give one input: --lammps-dump FILE or --final-csv DIR");
  if (o.final_dir && o.centres == "mass")
    throw UsageError("--centres mass needs masses, which final_spheres.csv lacks");
  return std::nullopt;
}

/// The configuration of this run, for --config (the walls as used, so that it repeats exactly).
std::string configuration(const Options& o, const std::array<double, 6>& w) {
  using namespace grains_tools;
  std::vector<std::pair<std::string, std::string>> e;
  if (o.dump) e.emplace_back("lammps-dump", toml_string(*o.dump));
  if (o.final_dir) e.emplace_back("final-csv", toml_string(*o.final_dir));
  std::string walls = "[";
  for (std::size_t k = 0; k < 6; ++k) walls += (k ? ", " : "") + toml_number(w[k]);
  e.emplace_back("walls", walls + "]");
  e.emplace_back("centres", toml_string(o.centres));
  e.emplace_back("length-unit", toml_number(o.length_unit));
  for (auto& entry : packing::measure_config(o.measure)) e.push_back(std::move(entry));
  e.emplace_back("out", toml_string(*o.out));
  return config_text(program, e);
}

/// The box of a triplet_packing run: `cells` in DIR/config.toml.
std::array<double, 6> run_box(const fs::path& dir) {
  const fs::path file = dir / "config.toml";
  if (!fs::exists(file))
    throw std::runtime_error("cannot read " + file.string() + "; give --walls");
  for (const auto& item : grains_tools::read_config(file)) {
    if (item.name != "cells") continue;
    int c[3] = {0, 0, 0};
    for (std::size_t k = 0; k < 3 && item.inputs.size() == 3; ++k)
      c[k] = static_cast<int>(grains_tools::decimal_integer(item.inputs[k]).value_or(0));
    if (c[0] > 0 && c[1] > 0 && c[2] > 0)
      return {0.0, c[0] * cell_edge, 0.0, c[1] * cell_edge, 0.0, c[2] * cell_edge};
    throw std::runtime_error(file.string() +
                             ": cells is not three positive integers; give --walls");
  }
  throw std::runtime_error(file.string() + " names no cells; give --walls");
}

/// final_spheres.csv: x, y, z, r, id (a header line, then one sphere per line).
void read_final_spheres(const fs::path& file, std::vector<double>& x, std::vector<double>& y,
                        std::vector<double>& z, std::vector<double>& r,
                        std::vector<long long>& id) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot read " + file.string());
  std::string line;
  if (!std::getline(in, line) || line != "x,y,z,r,id")
    throw std::runtime_error(file.string() + ": expected the header 'x,y,z,r,id', got '" + line +
                             "'");
  for (std::size_t n = 2; std::getline(in, line); ++n) {
    double v[5];
    std::stringstream ss(line);
    std::string cell;
    for (double& d : v) {
      if (!std::getline(ss, cell, ','))
        throw std::runtime_error(file.string() + ", line " + std::to_string(n) +
                                 ": fewer than 5 values");
      try {
        d = std::stod(cell);
      } catch (const std::exception&) {
        throw std::runtime_error(file.string() + ", line " + std::to_string(n) + ": '" + cell +
                                 "' is not a number");
      }
    }
    x.push_back(v[0]);
    y.push_back(v[1]);
    z.push_back(v[2]);
    r.push_back(v[3]);
    id.push_back(static_cast<long long>(v[4]));
  }
}

int run(const Options& o) {
  std::vector<double> x, y, z, r, mass;
  std::vector<long long> body;
  std::array<double, 6> w{};
  try {  // an input that cannot be read is bad input (exit 2), like a bad flag
    if (o.dump) {
      auto snap = grains::io::read_lammps_dump(*o.dump);
      x = std::move(snap.x);
      y = std::move(snap.y);
      z = std::move(snap.z);
      r = std::move(snap.radius);
      body = std::move(snap.mol);
      mass = std::move(snap.mass);
      for (auto* v : {&x, &y, &z, &r})
        for (double& d : *v) d *= o.length_unit;
      if (o.centres == "mass" && mass.empty())
        throw std::invalid_argument("--centres mass: the dump has no mass column");
      w = *o.walls;
    } else {
      read_final_spheres(fs::path(*o.final_dir) / "final_spheres.csv", x, y, z, r, body);
      w = o.walls ? *o.walls : run_box(*o.final_dir);
    }
  } catch (const std::runtime_error& e) {
    throw std::invalid_argument(e.what());
  }
  const auto shape = grains::shapes::paper_triplet::spheres();
  const auto bed = grains::analysis::group_into_bodies(
      x, y, z, r, body,
      o.centres == "mass" ? std::span<const double>(mass) : std::span<const double>{},
      o.centres == "shape" ? std::span<const grains::PrimarySphere>(shape)
                           : std::span<const grains::PrimarySphere>{});
  const grains::analysis::AxisBox box{{w[0], w[2], w[4]}, {w[1], w[3], w[5]}};
  packing::check_contact_offset(o.measure, bed.spheres);
  fs::create_directories(*o.out);
  const auto pz = packing::phi_and_z(bed.spheres, bed.bodies, box, o.measure.options());
  const double contacts =
      static_cast<double>(grains::analysis::sphere_contacts(bed.spheres, {.contact_offset = 0.0}));
  {
    grains::io::CsvWriter f(
        fs::path(*o.out) / "final.csv",
        {"phi", "z", "sphere_contacts", "bodies", "spheres", "phi_whole_bodies", "z_offset_0.05",
         "z_ratio_1.15", "box_top", "lateral_gap", "lateral_gap_x_lo", "lateral_gap_x_hi",
         "lateral_gap_y_lo", "lateral_gap_y_hi"});
    f.row({pz.phi, pz.z, contacts, static_cast<double>(bed.bodies.size()),
           static_cast<double>(bed.spheres.size()), pz.phi_whole_bodies, pz.z_offset_0_05,
           pz.z_ratio_1_15, pz.box_top, pz.gaps.min, pz.gaps.x_lo, pz.gaps.x_hi, pz.gaps.y_lo,
           pz.gaps.y_hi});
    f.close();
  }
  const std::string note =
      packing::write_structure(*o.out, bed.spheres, bed.bodies, box, pz.region);
  grains::io::write_atomically(fs::path(*o.out) / "config.toml", configuration(o, w));
  std::printf(
      "%s: %zu bodies, %zu spheres; phi = %.6g (%s; exact %.6g, whole bodies %.6g), z = %.6g, "
      "lateral gap "
      "%.4g m, sphere contacts %.0f (%s) -> %s\n",
      program, bed.bodies.size(), bed.spheres.size(), pz.phi_selected,
      o.measure.phi_definition.c_str(), pz.phi, pz.phi_whole_bodies, pz.z, pz.gaps.min, contacts,
      note.c_str(), o.out->c_str());
  return 0;
}

}  // namespace

int run_main(int argc, char** argv) {
  Options o;
  try {
    if (auto rc = parse(argc, argv, o)) return *rc;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "%s: %s (see --help)\n", program, e.what());
    return 2;
  }
  try {
    return run(o);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s: error: %s\n", program, e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", program, e.what());
    return 1;
  }
}

int main(int argc, char** argv) { return grains::io::checked_exit(program, run_main(argc, argv)); }
