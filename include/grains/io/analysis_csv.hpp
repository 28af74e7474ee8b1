#pragma once
// The CSV files of a packing run, in the formats of docs/outputs.md (read by
// examples/triplet_packing/plot_figures.py). Every quantity in SI units; lengths in metres.
#include <cstddef>
#include <filesystem>
#include <grains/analysis/bond_orientational.hpp>
#include <grains/analysis/histogram.hpp>
#include <grains/analysis/radial_distribution.hpp>
#include <grains/io/csv.hpp>
#include <grains/state/body_arrays.hpp>
#include <span>
#include <string>
#include <vector>

namespace grains::io {

/// One line of series.csv.
struct SeriesRow {
  double t = 0.0;           ///< simulated time [s]
  double phi = 0.0;         ///< packing fraction in the virtual box [-]
  double z = 0.0;           ///< mean coordination number [-]
  double K_over_U = 0.0;    ///< kinetic over gravitational potential energy [-]
  double kinetic = 0.0;     ///< K, translational + rotational [J]
  double potential = 0.0;   ///< U = sum m g (z - z_floor) [J]
  double dissipated = 0.0;  ///< energy removed by damping and friction so far [J]
};

/// series.csv: t, phi, z, K_over_U, kinetic, potential, dissipated, then any extra columns.
/// Streamed (CsvWriter::streamed): appended row by row, resumable; the other tables are written
/// whole at their close.
class SeriesCsv {
 public:
  explicit SeriesCsv(const std::filesystem::path& path, std::vector<std::string> extra_columns = {})
      : writer_(path, header(std::move(extra_columns)), CsvWriter::streamed) {}
  /// Continues a series written earlier after its first `keep_bytes` bytes (CsvWriter's resume).
  SeriesCsv(const std::filesystem::path& path, std::vector<std::string> extra_columns,
            std::uintmax_t keep_bytes)
      : writer_(path, header(std::move(extra_columns)), keep_bytes) {}
  std::uintmax_t bytes() { return writer_.bytes(); }
  /// `extra` holds one value per extra column. Flushed each row: the file is readable mid-run.
  void write(const SeriesRow& r, std::span<const double> extra = {}) {
    std::vector<double> v{r.t, r.phi, r.z, r.K_over_U, r.kinetic, r.potential, r.dissipated};
    v.insert(v.end(), extra.begin(), extra.end());
    writer_.row(v);
    writer_.flush();
  }

 private:
  static std::vector<std::string> header(std::vector<std::string> extra) {
    std::vector<std::string> h{"t", "phi", "z", "K_over_U", "kinetic", "potential", "dissipated"};
    h.insert(h.end(), extra.begin(), extra.end());
    return h;
  }
  CsvWriter writer_;
};

/// rdf.csv: r [m], g [-] (plus the pair counts, `pairs`).
inline void write_rdf(const std::filesystem::path& path, const analysis::RadialDistribution& rdf) {
  write_columns(path, {"r", "g", "pairs"}, {rdf.r, rdf.g, rdf.pairs});
}

/// g6.csv: r [m], G6 [-] (NaN where a shell has no pair), pairs.
inline void write_bond_correlation(const std::filesystem::path& path,
                                   const analysis::BondCorrelation& c,
                                   const std::string& name = "G6") {
  write_columns(path, {"r", name, "pairs"}, {c.r, c.G, c.pairs});
}

/// zeta_n.csv / zeta_lj.csv (any histogram): bin_lo, bin_hi, bin_center, count, density
/// (count / (in-range total x bin width)); under/overflow are not rows (the range covers the data
/// when built by analysis::histogram_from_zero).
inline void write_histogram(const std::filesystem::path& path, const analysis::Histogram& h) {
  CsvWriter w(path, {"bin_lo", "bin_hi", "bin_center", "count", "density"});
  for (std::size_t k = 0; k < h.bins(); ++k)
    w.row({h.bin_lo(k), h.bin_lo(k) + h.bin_width(), h.bin_center(k), h.counts()[k], h.density(k)});
  w.close();
}

/// final_spheres.csv: x, y, z, r [m], id (owner body index) of every primary sphere.
inline void write_spheres(const std::filesystem::path& path, const SphereArrays& s) {
  CsvWriter w(path, {"x", "y", "z", "r", "id"});
  for (std::size_t i = 0; i < s.size(); ++i)
    w.row({s.x[i], s.y[i], s.z[i], s.radius[i], static_cast<double>(s.owner[i])});
  w.close();
}

/// One line of summary.csv (figures 10-11): a case (ε) over its realizations.
struct SummaryRow {
  double epsilon = 0.0;       ///< long-range strength, in the unit the producing program states [-]
  double phi_mean = 0.0;      ///< mean final φ over realizations [-]
  double phi_err = 0.0;       ///< standard error of that mean [-]
  double z_mean = 0.0;        ///< mean final z [-]
  double z_err = 0.0;         ///< standard error of that mean [-]
  double realizations = 0.0;  ///< number of realizations [-]
};

/// summary.csv: epsilon, phi_mean, phi_err, z_mean, z_err, realizations.
inline void write_summary(const std::filesystem::path& path, std::span<const SummaryRow> rows) {
  CsvWriter w(path, {"epsilon", "phi_mean", "phi_err", "z_mean", "z_err", "realizations"});
  for (const auto& r : rows)
    w.row({r.epsilon, r.phi_mean, r.phi_err, r.z_mean, r.z_err, r.realizations});
  w.close();
}

}  // namespace grains::io
