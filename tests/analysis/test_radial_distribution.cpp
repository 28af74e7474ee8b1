// g(r): ideal gas (g -> 1 within Poisson error), the FCC first shell (12 neighbours), and the
// intra-triplet bond peak at d = 0.225 µm.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <grains/analysis/radial_distribution.hpp>
#include <numbers>
#include <random>

#include "grains_test.hpp"
#include "lattices.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_radial_distribution {

using grains::analysis::AxisBox;

TEST_CASE("ideal gas: g(r) = 1 within the statistical error", "[analysis][rdf]") {
  // 30000 uniform points in a 6 µm cube, reference region 1 µm in from each face (= r_max, so no
  // shell leaves the gas). Expected count per shell mu_k = N_ref rho V_k; every pair of reference
  // points is counted from both ends, so Var C_k <= 2 mu_k (Poisson, doubled). Shells with
  // mu_k >= 100 are tested at 5 sigma: the chance of a false alarm over 100 shells is < 1e-4.
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(0.0, 6e-6);
  grains::SphereArrays s;
  s.resize(30000);
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.x[i] = u(rng);
    s.y[i] = u(rng);
    s.z[i] = u(rng);
    s.radius[i] = 0.05e-6;
    s.owner[i] = static_cast<std::uint32_t>(i);
  }
  const AxisBox bulk{Eigen::Vector3d::Constant(1e-6), Eigen::Vector3d::Constant(5e-6)};
  const auto rdf = grains::analysis::radial_distribution(s, bulk);
  REQUIRE(rdf.g.size() == 100);
  CHECK(std::abs(rdf.r[22] - 0.225e-6) <= 1e-12 * 0.225e-6);
  int tested = 0;
  for (std::size_t k = 0; k < rdf.g.size(); ++k) {
    const double a = k * 0.01e-6, b = a + 0.01e-6;
    const double mu = rdf.reference_spheres * rdf.density * 4.0 / 3.0 * std::numbers::pi *
                      (b * b * b - a * a * a);
    if (mu < 100.0) continue;
    ++tested;
    INFO("shell " << k << " g " << rdf.g[k] << " mu " << mu);
    CHECK(std::abs(rdf.g[k] - 1.0) <= 5.0 * std::sqrt(2.0 / mu));
  }
  CHECK(tested >= 80);
  // The density is the true one up to its own Poisson error (N_ref ~ 9500: 1.1 %, 5 sigma).
  const double rho = 30000 / std::pow(6e-6, 3);
  CHECK(std::abs(rdf.density / rho - 1.0) <=
        5.0 / std::sqrt(static_cast<double>(rdf.reference_spheres)));
}

TEST_CASE("FCC lattice: 12 neighbours in the shell at a_nn", "[analysis][rdf]") {
  const double a_nn = 0.405e-6, A = a_nn * std::sqrt(2.0);
  grains::SphereArrays s;
  grains::BodyArrays b;
  grains_test::single_sphere_bodies(grains_test::fcc_sites(8, A), 0.2e-6, s, b);
  const AxisBox interior{Eigen::Vector3d::Constant(2.1 * A), Eigen::Vector3d::Constant(5.4 * A)};
  const double rho = 4.0 / (A * A * A);
  const auto rdf = grains::analysis::radial_distribution(s, interior, {.density = rho});
  // a_nn = 0.405 µm sits mid-shell 40 = [0.40, 0.41) µm; the second shell A = 0.5728 µm in 57.
  const double dr = 0.01e-6;
  const auto shell_volume = [&](std::size_t k) {
    return 4.0 / 3.0 * std::numbers::pi * (std::pow((k + 1) * dr, 3) - std::pow(k * dr, 3));
  };
  const double n_ref = static_cast<double>(rdf.reference_spheres);
  CHECK(rdf.pairs[40] == 12.0 * n_ref);
  CHECK(std::abs(rdf.g[40] * n_ref * rho * shell_volume(40) - 12.0 * n_ref) <=
        1e-12 * 12.0 * n_ref);
  CHECK(rdf.pairs[57] == 6.0 * n_ref);
  double others = 0.0;
  for (std::size_t k = 0; k < 58; ++k)
    if (k != 40 && k != 57) others += rdf.pairs[k];
  CHECK(others == 0.0);
}

TEST_CASE("randomly oriented triplets: the intra-body bond peak in the shell holding d = 0.225 µm",
          "[analysis][rdf]") {
  const double a = 0.1e-6, bb = 0.2e-6, d = 0.225e-6;
  grains::SphereArrays s;
  const int per_axis = 3, n = per_axis * per_axis * per_axis;
  s.resize(3 * n);
  std::mt19937_64 rng(5);
  int body = 0;
  for (int i = 0; i < per_axis; ++i)
    for (int j = 0; j < per_axis; ++j)
      for (int k = 0; k < per_axis; ++k, ++body) {
        // 2.5 µm apart: no pair of different triplets within r_max = 1 µm.
        const Eigen::Vector3d c = 2.5e-6 * Eigen::Vector3d(i, j, k);
        std::uniform_real_distribution<double> angle(0.0, 2.0 * std::numbers::pi);
        const Eigen::Quaterniond q(Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitZ()) *
                                   Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitY()) *
                                   Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitX()));
        const Eigen::Vector3d off[3] = {
            {0, 0, 0}, {d * 0.5, d * std::sqrt(0.75), 0}, {d * 0.5, -d * std::sqrt(0.75), 0}};
        for (int m = 0; m < 3; ++m) {
          const Eigen::Vector3d p = c + q * off[m];
          s.x[3 * body + m] = p.x();
          s.y[3 * body + m] = p.y();
          s.z[3 * body + m] = p.z();
          s.radius[3 * body + m] = m == 0 ? bb : a;
          s.owner[3 * body + m] = static_cast<std::uint32_t>(body);
        }
      }
  const AxisBox all{Eigen::Vector3d::Constant(-1e-6), Eigen::Vector3d::Constant(6e-6)};
  const auto rdf = grains::analysis::radial_distribution(s, all);
  const auto peak = std::max_element(rdf.g.begin(), rdf.g.end()) - rdf.g.begin();
  CHECK(peak == 22);                // [0.22, 0.23) µm
  CHECK(rdf.pairs[22] == 4.0 * n);  // two bonds per triplet, each seen from both ends
  // The small-small distance 2 d sin(60°) = 0.3897 µm: shell 38.
  CHECK(rdf.pairs[38] == 2.0 * n);
  const auto inter = grains::analysis::radial_distribution(s, all, {.include_intra_body = false});
  CHECK(std::all_of(inter.pairs.begin(), inter.pairs.end(), [](double c) { return c == 0.0; }));
}

TEST_CASE("bulk region: 1 µm in from the walls and below the bed top", "[analysis][rdf]") {
  const AxisBox container{{0, 0, 0}, {8e-6, 8e-6, 24e-6}};
  const auto b = grains::analysis::bulk_region(container, 12e-6);
  CHECK(b.lo == Eigen::Vector3d(1e-6, 1e-6, 1e-6));
  CHECK(b.hi == Eigen::Vector3d(7e-6, 7e-6, 11e-6));
  CHECK_THROWS_WITH(grains::analysis::bulk_region(container, 1.5e-6),
                    grains_test::contains("lo < hi"));
}

TEST_CASE("radial_distribution refuses bad input", "[analysis][rdf]") {
  grains::SphereArrays s;
  grains::BodyArrays b;
  grains_test::single_sphere_bodies({{0, 0, 0}}, 0.1e-6, s, b);
  const AxisBox box{Eigen::Vector3d::Constant(-1e-6), Eigen::Vector3d::Constant(1e-6)};
  CHECK_THROWS_WITH(grains::analysis::radial_distribution(s, box, {.shell_width = 0.0}),
                    grains_test::contains("shell_width"));
  const AxisBox empty{Eigen::Vector3d::Constant(1e-6), Eigen::Vector3d::Constant(2e-6)};
  CHECK_THROWS_WITH(grains::analysis::radial_distribution(s, empty),
                    grains_test::contains("no sphere centre"));
}

}  // namespace file_test_radial_distribution
