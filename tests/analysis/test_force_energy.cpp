// Force ratios, histograms and the energy ratio K/U on hand-computed cases.
#include <cmath>
#include <grains/analysis/energy_ratio.hpp>
#include <grains/analysis/force_ratios.hpp>
#include <grains/analysis/histogram.hpp>
#include <vector>

#include "grains_test.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_force_energy {

TEST_CASE("force ratio is |F| over the body's weight", "[analysis][force]") {
  const double g = 9.81, m1 = 3.3e-17, m2 = 6.6e-17;
  const std::vector<double> fx{3 * m1 * g, 0.0}, fy{4 * m1 * g, 0.0}, fz{0.0, -m2 * g};
  const std::vector<double> mass{m1, m2};
  std::vector<double> zeta(2);
  grains::analysis::force_ratios(fx, fy, fz, mass, g, zeta);
  CHECK(std::abs(zeta[0] - 5.0) <= 1e-15 * 5.0);
  CHECK(std::abs(zeta[1] - 1.0) <= 1e-15);
  const std::vector<double> x{0.5, 2.0}, y{0.5, 0.5}, z{0.5, 0.5};
  const grains::analysis::AxisBox region{{0, 0, 0}, {1, 1, 1}};
  const auto inside =
      grains::analysis::force_ratios_in_region(fx, fy, fz, mass, g, x, y, z, region);
  REQUIRE(inside.size() == 1);
  CHECK(inside[0] == zeta[0]);
  const std::vector<double> bad_mass{m1, 0.0};
  CHECK_THROWS_WITH(grains::analysis::force_ratios(fx, fy, fz, bad_mass, g, zeta),
                    grains_test::contains("mass of body 1"));
}

TEST_CASE("histogram bins, edges and out-of-range counts", "[analysis][force]") {
  grains::analysis::Histogram h(0.0, 10.0, 5);
  for (double v : {0.0, 1.9, 2.0, 9.99, 10.0, -0.1, 10.1}) h.add(v);
  CHECK(h.counts() == std::vector<double>{2, 1, 0, 0, 2});
  CHECK(h.underflow() == 1);
  CHECK(h.overflow() == 1);
  CHECK(h.bin_center(0) == 1.0);
  CHECK(std::abs(h.density(0) - 2.0 / (5.0 * 2.0)) <= 1e-15);
  CHECK_THROWS_WITH(h.add(std::nan("")), grains_test::contains("NaN"));
  const std::vector<double> v{0.0, 1.0, 4.0};
  const auto a = grains::analysis::histogram_from_zero(v, 4);
  CHECK(a.hi() == 4.0);
  CHECK(a.counts() == std::vector<double>{1, 1, 0, 1});
  CHECK_THROWS_WITH(grains::analysis::Histogram(1.0, 1.0, 3), grains_test::contains("lo < hi"));
}

TEST_CASE("kinetic and potential energy, K/U", "[analysis][energy]") {
  grains::BodyArrays b;
  b.resize(2);
  b.mass = {2.0e-17, 4.0e-17};
  b.z = {1e-6, 3e-6};
  b.vx = {1e-3, 0.0};
  b.vz = {0.0, -2e-3};
  b.ix = {1e-30, 2e-30};
  b.iy = {1e-30, 2e-30};
  b.iz = {3e-30, 2e-30};
  b.wz = {100.0, 0.0};
  b.wx = {0.0, 50.0};
  const double g = 9.81, floor = 0.5e-6;
  const auto e = grains::analysis::energies(b, g, floor);
  const double kt = 0.5 * 2e-17 * 1e-6 + 0.5 * 4e-17 * 4e-6;
  const double kr = 0.5 * 3e-30 * 1e4 + 0.5 * 2e-30 * 2500;
  const double u = 2e-17 * g * 0.5e-6 + 4e-17 * g * 2.5e-6;
  CHECK(std::abs(e.kinetic_translational - kt) <= 1e-15 * kt);
  CHECK(std::abs(e.kinetic_rotational - kr) <= 1e-15 * kr);
  CHECK(std::abs(e.potential - u) <= 1e-15 * u);
  CHECK(std::abs(e.k_over_u() - (kt + kr) / u) <= 1e-14 * (kt + kr) / u);
  CHECK_THROWS_WITH(grains::analysis::energies(b, g, 2e-6), grains_test::contains("below z_floor"));
}

}  // namespace file_test_force_energy
