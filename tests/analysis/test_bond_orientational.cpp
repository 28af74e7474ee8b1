// Spherical harmonics against closed forms and the addition theorem; Steinhardt order of a perfect
// FCC crystal against the literature and an independent Legendre-sum evaluation; G6 = 1 in a
// perfect crystal; G6 of a random packing against brute force via the addition theorem.
#include <Eigen/Geometry>
#include <cmath>
#include <complex>
#include <grains/analysis/bond_orientational.hpp>
#include <grains/analysis/spherical_harmonics.hpp>
#include <numbers>
#include <random>
#include <vector>

#include "grains_test.hpp"
#include "lattices.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_bond_orientational {

using grains::analysis::AxisBox;
using cd = std::complex<double>;
constexpr double pi = std::numbers::pi;

namespace {
// Legendre polynomials, closed forms.
double legendre(int l, double x) {
  switch (l) {
    case 4:
      return (35 * std::pow(x, 4) - 30 * x * x + 3) / 8;
    case 6:
      return (231 * std::pow(x, 6) - 315 * std::pow(x, 4) + 105 * x * x - 5) / 16;
    default:
      throw std::logic_error("legendre: degree not tabulated");
  }
}
}  // namespace

TEST_CASE("spherical harmonics match their closed forms", "[analysis][bond]") {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<cd> y(2 * 16 + 1);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Vector3d v(u(rng), u(rng), u(rng));
    v.normalize();
    const double c = v.z(), s = std::sqrt(1 - c * c), phi = std::atan2(v.y(), v.x());
    const auto e = [&](int m) { return std::polar(1.0, m * phi); };
    const auto near = [](cd a, cd b) { return std::abs(a - b) <= 1e-14; };
    INFO("direction " << v.transpose());
    grains::analysis::spherical_harmonics(0, v.x(), v.y(), v.z(), y.data());
    CHECK(near(y[0], 0.5 / std::sqrt(pi)));
    grains::analysis::spherical_harmonics(1, v.x(), v.y(), v.z(), y.data());
    CHECK(near(y[1], std::sqrt(3 / (4 * pi)) * c));
    CHECK(near(y[2], -std::sqrt(3 / (8 * pi)) * s * e(1)));
    CHECK(near(y[0], std::sqrt(3 / (8 * pi)) * s * e(-1)));
    grains::analysis::spherical_harmonics(2, v.x(), v.y(), v.z(), y.data());
    CHECK(near(y[2], std::sqrt(5 / (16 * pi)) * (3 * c * c - 1)));
    CHECK(near(y[3], -std::sqrt(15 / (8 * pi)) * s * c * e(1)));
    CHECK(near(y[4], 0.25 * std::sqrt(15 / (2 * pi)) * s * s * e(2)));
    grains::analysis::spherical_harmonics(6, v.x(), v.y(), v.z(), y.data());
    CHECK(near(y[6], std::sqrt(13 / pi) / 32 *
                         (231 * std::pow(c, 6) - 315 * std::pow(c, 4) + 105 * c * c - 5)));
    CHECK(
        near(y[9], -std::sqrt(1365 / pi) / 32 * std::pow(s, 3) * (11 * c * c * c - 3 * c) * e(3)));
    CHECK(near(y[12], std::sqrt(3003 / pi) / 64 * std::pow(s, 6) * e(6)));
    CHECK(near(y[3], -std::conj(y[9])));  // Y_6^{-3} = (-1)^3 conj(Y_6^3)
    // Addition theorem: sum_m |Y_l^m|^2 = (2l+1)/(4 pi), for a high degree as well.
    for (int l : {6, 12}) {
      grains::analysis::spherical_harmonics(l, v.x(), v.y(), v.z(), y.data());
      double sum = 0;
      for (int m = 0; m <= 2 * l; ++m) sum += std::norm(y[static_cast<std::size_t>(m)]);
      CHECK(std::abs(sum - (2 * l + 1) / (4 * pi)) <= 1e-12 * (2 * l + 1) / (4 * pi));
    }
  }
  CHECK_THROWS_WITH(grains::analysis::spherical_harmonics(17, 0, 0, 1, y.data()),
                    grains_test::contains("l = 17"));
}

TEST_CASE("perfect FCC: Steinhardt q4, q6 and G6 = 1", "[analysis][bond]") {
  const double a_nn = 0.4e-6, A = a_nn * std::sqrt(2.0);
  const auto sites = grains_test::fcc_sites(7, A);
  grains::SphereArrays s;
  grains::BodyArrays b;
  grains_test::single_sphere_bodies(sites, 0.2e-6, s, b);
  // Independent value from the addition theorem: q_l^2 = (1/N^2) sum_{j,k} P_l(n_j . n_k) over the
  // 12 bond directions (±1, ±1, 0)/sqrt(2) and permutations.
  std::vector<Eigen::Vector3d> bonds;
  for (int i = 0; i < 3; ++i)
    for (int sa : {-1, 1})
      for (int sb : {-1, 1}) {
        Eigen::Vector3d v = Eigen::Vector3d::Zero();
        v[i] = sa;
        v[(i + 1) % 3] = sb;
        bonds.push_back(v.normalized());
      }
  REQUIRE(bonds.size() == 12);
  const double cutoff = 0.5 * (a_nn + A);  // between the first and second shells
  const AxisBox interior{Eigen::Vector3d::Constant(0.9 * A), Eigen::Vector3d::Constant(5.1 * A)};
  for (int l : {4, 6}) {
    double sum = 0;
    for (const auto& p : bonds)
      for (const auto& q : bonds) sum += legendre(l, p.dot(q));
    const double q_ref = std::sqrt(sum) / 12.0;
    const auto order = grains::analysis::bond_order(s, {.l = l, .neighbor_cutoff = cutoff});
    INFO("l = " << l << " reference " << q_ref);
    for (std::size_t i = 0; i < sites.size(); ++i)
      if (interior.contains(s.x[i], s.y[i], s.z[i])) {
        REQUIRE(order.neighbors[i] == 12);
        CHECK(std::abs(order.q_local[i] - q_ref) <= 1e-12 * q_ref);
      }
    // Literature (Steinhardt et al. 1983, Table I; more digits in later work): fcc Q4 = 0.19094,
    // Q6 = 0.57452.
    CHECK(std::abs(q_ref - (l == 4 ? 0.19094 : 0.57452)) <= 1e-5);
  }
  const auto order = grains::analysis::bond_order(s, {.l = 6, .neighbor_cutoff = cutoff});
  // Reference points whose partners up to r_max = 1 µm are all interior sites too.
  const AxisBox core{Eigen::Vector3d::Constant(0.9 * A + 1e-6),
                     Eigen::Vector3d::Constant(5.1 * A - 1e-6)};
  const auto g6 = grains::analysis::bond_correlation(s.x, s.y, s.z, order, core);
  int shells_with_pairs = 0;
  for (std::size_t k = 0; k < g6.G.size(); ++k) {
    if (g6.pairs[k] == 0) {
      CHECK(std::isnan(g6.G[k]));
      continue;
    }
    ++shells_with_pairs;
    CHECK(std::abs(g6.G[k] - 1.0) <= 1e-12);
  }
  CHECK(shells_with_pairs >= 5);
}

TEST_CASE("G6 of random points equals brute force via the addition theorem", "[analysis][bond]") {
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(0.0, 2e-6);
  const std::size_t n = 250;
  std::vector<double> x(n), y(n), z(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = u(rng);
    y[i] = u(rng);
    z[i] = u(rng);
  }
  const double cutoff = 0.45e-6;
  const std::vector<std::uint32_t> owner;
  const auto order =
      grains::analysis::bond_order(x, y, z, owner, {.l = 6, .neighbor_cutoff = cutoff});
  const AxisBox region{Eigen::Vector3d::Constant(0.5e-6), Eigen::Vector3d::Constant(1.5e-6)};
  const grains::analysis::BondCorrelationOptions copt{.shell_width = 0.05e-6, .shells = 20};
  const auto g6 = grains::analysis::bond_correlation(x, y, z, order, region, copt);
  // Brute force: psi_i . conj(psi_j) = sum_{a in bonds(i), b in bonds(j)} P_6(n_a . n_b) /
  // sqrt(S_ii S_jj), with S_ij the same double sum (the normalisation cancels 13/(4 pi) and 1/N_b).
  std::vector<std::vector<Eigen::Vector3d>> nb(n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      const Eigen::Vector3d d(x[j] - x[i], y[j] - y[i], z[j] - z[i]);
      if (j != i && d.norm() < cutoff) nb[i].push_back(d.normalized());
    }
  const auto S = [&](std::size_t i, std::size_t j) {
    double sum = 0;
    for (const auto& a : nb[i])
      for (const auto& b : nb[j]) sum += legendre(6, a.dot(b));
    return sum;
  };
  std::vector<double> self(n);
  for (std::size_t i = 0; i < n; ++i) self[i] = nb[i].empty() ? 0.0 : S(i, i);
  std::vector<double> sum(20, 0.0), cnt(20, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    if (nb[i].empty() || !region.contains(x[i], y[i], z[i])) continue;
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i || nb[j].empty()) continue;
      const double r =
          std::sqrt(std::pow(x[j] - x[i], 2) + std::pow(y[j] - y[i], 2) + std::pow(z[j] - z[i], 2));
      const auto k = static_cast<std::size_t>(r / 0.05e-6);
      if (k >= 20) continue;
      sum[k] += S(i, j) / std::sqrt(self[i] * self[j]);
      cnt[k] += 1;
    }
  }
  for (std::size_t k = 0; k < 20; ++k) {
    INFO("shell " << k);
    CHECK(g6.pairs[k] == cnt[k]);
    if (cnt[k] > 0) CHECK(std::abs(g6.G[k] - sum[k] / cnt[k]) <= 1e-12);
  }
}

TEST_CASE("bond order refuses bad input", "[analysis][bond]") {
  const std::vector<double> x{0.0}, y{0.0}, z{0.0};
  const std::vector<std::uint32_t> owner;
  CHECK_THROWS_WITH(grains::analysis::bond_order(x, y, z, owner, {}),
                    grains_test::contains("neighbor_cutoff"));
  CHECK_THROWS_WITH(grains::analysis::bond_order(
                        x, y, z, owner, {.neighbor_cutoff = 1e-6, .include_intra_body = false}),
                    grains_test::contains("owner"));
}

}  // namespace file_test_bond_orientational
