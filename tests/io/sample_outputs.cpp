// Writes tiny synthetic run outputs through grains::io (the exact formats the example writes) for
// the plot-script test: argv[1] = output folder.
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <grains/io/analysis_csv.hpp>
#include <limits>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTPUT_DIR\n", argv[0]);
    return 2;
  }
  try {
    namespace ga = grains::analysis;
    const std::filesystem::path dir = argv[1];
    std::filesystem::create_directories(dir);
    {
      grains::io::SeriesCsv series(dir / "series.csv");
      for (int k = 0; k <= 20; ++k) {
        const double t = 2.5e-4 * k, relax = std::exp(-t / 5e-4);
        series.write({.t = t,
                      .phi = 0.55 - 0.46 * relax,
                      .z = 9.3 * (1 - relax),
                      .K_over_U = 0.5 * relax + 1e-9,
                      .kinetic = 1e-16 * relax,
                      .potential = 2e-16,
                      .dissipated = 1e-16 * (1 - relax)});
      }
    }
    ga::RadialDistribution rdf;
    ga::BondCorrelation g6;
    for (int k = 0; k < 100; ++k) {
      const double r = (k + 0.5) * 0.01e-6;
      rdf.r.push_back(r);
      rdf.g.push_back(k < 18 ? 0.0 : 1.0 + 2.0 * std::exp(-std::pow((r - 0.225e-6) / 0.01e-6, 2)));
      rdf.pairs.push_back(100.0 * k);
      g6.r.push_back(r);
      g6.G.push_back(k < 15 ? std::numeric_limits<double>::quiet_NaN()
                            : 0.086 + 0.5 * std::exp(-r / 0.3e-6));
      g6.pairs.push_back(k < 15 ? 0.0 : 10.0 * k);
    }
    grains::io::write_rdf(dir / "rdf.csv", rdf);
    grains::io::write_bond_correlation(dir / "g6.csv", g6);
    std::vector<double> zn, zlj;
    for (int i = 0; i < 200; ++i) {
      zn.push_back(std::pow(1.03, i % 97));
      zlj.push_back(5.0 * std::abs(std::sin(0.1 * i)));
    }
    grains::io::write_histogram(dir / "zeta_n.csv", ga::histogram_from_zero(zn, 20));
    grains::io::write_histogram(dir / "zeta_lj.csv", ga::histogram_from_zero(zlj, 20));
    grains::SphereArrays s;
    s.resize(30);
    for (std::size_t i = 0; i < s.size(); ++i) {
      s.x[i] = 0.8e-6 * static_cast<double>(i % 5) + 0.2e-6 * static_cast<double>(i % 3);
      s.y[i] = 0.3e-6 * static_cast<double>(i % 4);
      s.z[i] = 0.8e-6 * static_cast<double>(i / 10) + 0.2e-6;
      s.radius[i] = i % 3 == 0 ? 0.2e-6 : 0.1e-6;
      s.owner[i] = static_cast<std::uint32_t>(i / 3);
    }
    grains::io::write_spheres(dir / "final_spheres.csv", s);
    const std::vector<grains::io::SummaryRow> rows{{0.0, 0.548, 0.008, 9.3, 0.7, 10},
                                                   {25.0, 0.477, 0.007, 9.8, 0.7, 10},
                                                   {50.0, 0.359, 0.009, 10.32, 0.2, 10}};
    grains::io::write_summary(dir / "summary.csv", rows);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sample_outputs: %s\n", e.what());
    return 1;
  }
  return 0;
}
