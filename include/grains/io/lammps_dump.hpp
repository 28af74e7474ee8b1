#pragma once
// Reading a packing written by LAMMPS (`dump custom`, text), for grains' analysis of packings made
// by other codes (docs/analysis.md, "Packings from other codes"). A dump is a sequence of
// snapshots, each
//   ITEM: TIMESTEP / N / ITEM: NUMBER OF ATOMS / n / ITEM: BOX BOUNDS ... / three lines lo hi
//   [tilt] / ITEM: ATOMS name1 name2 ... / n lines of values
// (the LAMMPS manual, dump command). read_lammps_dump() returns the last snapshot's columns id,
// mol, x, y, z (or xu, yu, zu), radius (or diameter / 2) and, when present, mass, in the file's
// units (convert to SI before the analysis: LAMMPS "si" units are SI already). Scaled coordinates
// (xs, ...) and triclinic boxes are refused with a message. Every malformed line is an error
// naming the file and the line.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace grains::io {

/// One snapshot of a LAMMPS dump: per atom, in file order.
struct LammpsSnapshot {
  long long timestep = 0;
  double box_lo[3] = {0, 0, 0}, box_hi[3] = {0, 0, 0};  ///< the simulation box [length unit]
  std::vector<long long> id, mol;                       ///< atom id, molecule (body) id
  std::vector<double> x, y, z, radius;                  ///< [length unit]
  std::vector<double> mass;                             ///< [mass unit]; empty when not dumped
  std::size_t size() const noexcept { return id.size(); }
};

/// The last snapshot of the text dump `path`. Throws std::runtime_error naming the file and line
/// for anything it cannot read.
inline LammpsSnapshot read_lammps_dump(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in)
    throw std::runtime_error("grains::io::read_lammps_dump: cannot open '" + path.string() + "'");
  const auto fail = [&](std::size_t line, const std::string& what) {
    throw std::runtime_error("grains::io::read_lammps_dump: " + path.string() + ", line " +
                             std::to_string(line) + ": " + what);
  };
  LammpsSnapshot last;
  bool any = false;
  std::string text;
  std::size_t line = 0;
  const auto next = [&](const char* expected) {
    if (!std::getline(in, text))
      fail(line + 1, std::string("the file ends where ") + expected + " was expected");
    ++line;
  };
  const auto number_line = [&](const char* what) -> long long {
    next(what);
    std::istringstream ss(text);
    long long v = 0;
    std::string rest;
    if (!(ss >> v) || (ss >> rest))
      fail(line, std::string("expected ") + what + ", got '" + text + "'");
    return v;
  };
  while (std::getline(in, text)) {
    ++line;
    if (text.find_first_not_of(" \t\r") == std::string::npos) continue;
    if (text.rfind("ITEM: TIMESTEP", 0) != 0)
      fail(line, "expected 'ITEM: TIMESTEP', got '" + text + "'");
    LammpsSnapshot s;
    s.timestep = number_line("the timestep");
    next("'ITEM: NUMBER OF ATOMS'");
    if (text.rfind("ITEM: NUMBER OF ATOMS", 0) != 0)
      fail(line, "expected 'ITEM: NUMBER OF ATOMS', got '" + text + "'");
    const long long n = number_line("the number of atoms");
    if (n < 0) fail(line, "a negative number of atoms");
    next("'ITEM: BOX BOUNDS'");
    if (text.rfind("ITEM: BOX BOUNDS", 0) != 0)
      fail(line, "expected 'ITEM: BOX BOUNDS', got '" + text + "'");
    if (text.find("xy") != std::string::npos)
      fail(
          line,
          "a triclinic box; grains reads orthogonal boxes only (the walls are given apart anyway)");
    for (int a = 0; a < 3; ++a) {
      next("a box bound");
      std::istringstream ss(text);
      if (!(ss >> s.box_lo[a] >> s.box_hi[a]))
        fail(line, "expected two box bounds, got '" + text + "'");
    }
    next("'ITEM: ATOMS'");
    if (text.rfind("ITEM: ATOMS", 0) != 0)
      fail(line, "expected 'ITEM: ATOMS ...', got '" + text + "'");
    std::vector<std::string> names;
    {
      std::istringstream ss(text.substr(11));
      for (std::string w; ss >> w;) names.push_back(w);
    }
    const auto column = [&](std::initializer_list<const char*> options) -> long {
      for (const char* o : options) {
        const auto it = std::find(names.begin(), names.end(), o);
        if (it != names.end()) return static_cast<long>(it - names.begin());
      }
      return -1;
    };
    const long c_id = column({"id"}), c_mol = column({"mol"}), c_x = column({"x", "xu"}),
               c_y = column({"y", "yu"}), c_z = column({"z", "zu"}), c_r = column({"radius"}),
               c_d = column({"diameter"}), c_m = column({"mass"});
    if (column({"xs", "xsu"}) >= 0 && c_x < 0)
      fail(line, "scaled coordinates (xs ...); dump x y z or xu yu zu");
    std::string missing;
    for (const auto& [c, name] : {std::pair{c_id, "id"}, std::pair{c_mol, "mol"},
                                  std::pair{c_x, "x"}, std::pair{c_y, "y"}, std::pair{c_z, "z"}})
      if (c < 0) missing += std::string(missing.empty() ? "" : ", ") + name;
    if (c_r < 0 && c_d < 0)
      missing += std::string(missing.empty() ? "" : ", ") + "radius (or diameter)";
    if (!missing.empty())
      fail(line, "the ATOMS columns lack " + missing +
                     "; dump at least 'id mol x y z radius' (mass optional)");
    std::vector<std::string> cells(names.size());
    for (long long k = 0; k < n; ++k) {
      next("an atom line");
      std::istringstream ss(text);
      for (auto& c : cells)
        if (!(ss >> c))
          fail(line, "an atom line with fewer than " + std::to_string(names.size()) + " values");
      const auto value = [&](long c) {
        std::size_t used = 0;
        double v = 0.0;
        try {
          v = std::stod(cells[static_cast<std::size_t>(c)], &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != cells[static_cast<std::size_t>(c)].size())
          fail(line, "'" + cells[static_cast<std::size_t>(c)] + "' in column " +
                         names[static_cast<std::size_t>(c)] + " is not a number");
        return v;
      };
      s.id.push_back(static_cast<long long>(value(c_id)));
      s.mol.push_back(static_cast<long long>(value(c_mol)));
      s.x.push_back(value(c_x));
      s.y.push_back(value(c_y));
      s.z.push_back(value(c_z));
      s.radius.push_back(c_r >= 0 ? value(c_r) : 0.5 * value(c_d));
      if (c_m >= 0) s.mass.push_back(value(c_m));
    }
    last = std::move(s);
    any = true;
  }
  if (!any) fail(line, "no snapshot (no 'ITEM: TIMESTEP')");
  return last;
}

}  // namespace grains::io
