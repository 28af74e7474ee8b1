#pragma once
// Running the built tools as a user would, and reading what they write (tests/example).
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "grains_test.hpp"

namespace grains_test {

/// Exit status of `exe args` (-1 if it did not exit), its stdout and stderr in log_base.stdout and
/// log_base.stderr, its stderr also in `err`.
inline int run_tool(const std::string& exe, const std::string& args,
                    const std::filesystem::path& log_base, std::string* err = nullptr) {
  std::filesystem::create_directories(log_base.parent_path());
  const std::filesystem::path log = log_base.string() + ".stderr";
  const std::string cmd = std::string("\"") + exe + "\" " + args + " > \"" + log_base.string() +
                          ".stdout\" 2> \"" + log.string() + "\"";
  const int status = std::system(cmd.c_str());
  if (err) {
    std::ifstream in(log);
    std::stringstream ss;
    ss << in.rdbuf();
    *err = ss.str();
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// A CSV table of numbers under a header.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  std::vector<double> column(const std::string& name) const {
    for (std::size_t c = 0; c < header.size(); ++c)
      if (header[c] == name) {
        std::vector<double> v;
        for (const auto& r : rows) v.push_back(r[c]);
        return v;
      }
    FAIL("column " << name << " missing");
    return {};
  }
};

inline Table read_csv(const std::filesystem::path& p) {
  REQUIRE(std::filesystem::exists(p));
  std::ifstream in(p);
  Table t;
  std::string line, cell;
  REQUIRE(std::getline(in, line));
  std::stringstream hs(line);
  while (std::getline(hs, cell, ',')) t.header.push_back(cell);
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::vector<double> row;
    while (std::getline(ls, cell, ',')) row.push_back(std::strtod(cell.c_str(), nullptr));
    REQUIRE(row.size() == t.header.size());
    t.rows.push_back(row);
  }
  return t;
}

/// The CSV text of p without the columns whose names start with one of `drop` (so "wall_seconds"
/// drops final_summary.csv's wall_seconds_mean and _err too); cells compared as written.
inline std::vector<std::vector<std::string>> csv_cells_without(
    const std::filesystem::path& p, const std::vector<std::string>& drop) {
  std::ifstream in(p);
  std::vector<std::vector<std::string>> rows;
  std::vector<bool> keep;
  std::string line, cell;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::vector<std::string> row;
    for (std::size_t c = 0; std::getline(ls, cell, ','); ++c) {
      if (rows.empty())
        keep.push_back(std::none_of(drop.begin(), drop.end(),
                                    [&](const std::string& d) { return cell.rfind(d, 0) == 0; }));
      if (c < keep.size() && keep[c]) row.push_back(cell);
    }
    rows.push_back(row);
  }
  return rows;
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace grains_test
