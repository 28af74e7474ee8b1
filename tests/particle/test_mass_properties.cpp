// grains::mass_properties against closed forms and an independent integration
// (reference_integration.hpp: exact chords in y, adaptive Gauss-Legendre in x and z).
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <grains/particle/mass_properties.hpp>
#include <grains/shapes/sigma2v_triplet.hpp>
#include <limits>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include "grains_test.hpp"
#include "reference_integration.hpp"

namespace file_test_mass_properties {

using grains::MassMethod;
using grains::MassProperties;
using grains::PrimarySphere;
using grains_test::contains;

namespace {

constexpr double pi = std::numbers::pi;

double ball_volume(double r) { return 4.0 / 3.0 * pi * r * r * r; }

/// Lens of two balls, Weisstein, "Sphere-Sphere Intersection", MathWorld, Eq. (16)
/// (== Kern & Bland 1948): V = pi (R + r - d)^2 (d^2 + 2dr - 3r^2 + 2dR + 6rR - 3R^2) / (12 d).
double lens_volume(double R, double r, double d) {
  return pi * (R + r - d) * (R + r - d) *
         (d * d + 2 * d * r - 3 * r * r + 2 * d * R + 6 * r * R - 3 * R * R) / (12 * d);
}

double bounding_radius(std::span<const PrimarySphere> s, const Eigen::Vector3d& com) {
  double L = 0;
  for (const auto& x : s) L = std::max(L, (x.center - com).norm() + x.radius);
  return L;
}

struct Errors {
  double volume, com, inertia;  // |dV|/V, |dCOM|/L, max|dI_ab|/max I_cc
};

/// Errors of p against (com, volume, inertia), normalised as MassProperties::relative_error_bound.
Errors errors(const MassProperties& p, const Eigen::Vector3d& com, double volume,
              const Eigen::Matrix3d& inertia, std::span<const PrimarySphere> s) {
  return {std::abs(p.volume - volume) / volume,
          (p.center_of_mass - com).norm() / bounding_radius(s, com),
          (p.inertia - inertia).cwiseAbs().maxCoeff() / inertia.diagonal().maxCoeff()};
}

Errors against_reference(const MassProperties& p, double density,
                         std::span<const PrimarySphere> s) {
  const Eigen::Vector3d o = s[0].center;
  const grains_test::ReferenceMoments r = grains_test::reference_moments(s, o);
  return errors(p, r.center_of_mass(o), r.volume, r.inertia(density), s);
}

Eigen::Quaterniond random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
}

template <std::size_t N>
std::array<PrimarySphere, N> transformed(const std::array<PrimarySphere, N>& s,
                                         const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  std::array<PrimarySphere, N> out = s;
  for (auto& x : out) x.center = R * x.center + t;
  return out;
}

template <std::size_t N>
std::array<PrimarySphere, N> scaled(const std::array<PrimarySphere, N>& s, double k) {
  std::array<PrimarySphere, N> out = s;
  for (auto& x : out) {
    x.center *= k;
    x.radius *= k;
  }
  return out;
}

// Shapes used across tests (unit scale).
const std::array<PrimarySphere, 3> three_common{PrimarySphere{{0, 0, 0}, 1.0},
                                                PrimarySphere{{1, 0, 0}, 0.8},
                                                PrimarySphere{{0.5, 0.8, 0.1}, 0.9}};
const std::array<PrimarySphere, 4> four_common{
    PrimarySphere{{0, 0, 0}, 1.0}, PrimarySphere{{1.2, 0.1, 0}, 0.7},
    PrimarySphere{{0.4, 1.1, 0.2}, 0.8}, PrimarySphere{{0.5, 0.4, 0.9}, 0.6}};
// A bent, non-planar chain: only neighbours overlap, so it is exact_pairwise.
const std::array<PrimarySphere, 4> chain4{
    PrimarySphere{{0, 0, 0}, 1.0}, PrimarySphere{{1.5, 0.2, 0}, 0.8},
    PrimarySphere{{2.1, 1.2, 0.4}, 0.6}, PrimarySphere{{1.6, 1.9, 1.1}, 0.7}};

/// Independent triple test: min over x of max_i (|x - c_i| - r_i) < 0. The minimum lies in the
/// plane of the centres (projecting x onto it shortens every |x - c_i|), and the function is
/// convex, so nested ternary search on that plane finds it.
double triple_depth(const PrimarySphere& a, const PrimarySphere& b, const PrimarySphere& c) {
  const Eigen::Vector3d u = (b.center - a.center).normalized();
  Eigen::Vector3d v = c.center - a.center;
  v = (v - v.dot(u) * u).normalized();
  const auto f = [&](double s, double t) {
    const Eigen::Vector3d x = a.center + s * u + t * v;
    return std::max({(x - a.center).norm() - a.radius, (x - b.center).norm() - b.radius,
                     (x - c.center).norm() - c.radius});
  };
  const double R = 10.0;
  const auto min_t = [&](double s) {
    double lo = -R, hi = R;
    for (int i = 0; i < 90; ++i) {
      const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
      if (f(s, m1) < f(s, m2))
        hi = m2;
      else
        lo = m1;
    }
    return f(s, 0.5 * (lo + hi));
  };
  double lo = -R, hi = R;
  for (int i = 0; i < 90; ++i) {
    const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
    if (min_t(m1) < min_t(m2))
      hi = m2;
    else
      lo = m1;
  }
  return min_t(0.5 * (lo + hi));
}

}  // namespace

TEST_CASE("reference integration reproduces closed forms and converges", "[particle][mass]") {
  const std::array<PrimarySphere, 1> unit{PrimarySphere{{0, 0, 0}, 1.0}};
  for (const int n : {10, 16})
    CHECK(grains_test::ReferenceIntegrator(unit, Eigen::Vector3d::Zero(), 1e-14, n).rule_defect() <
          1e-14);
  // A ball: V = 4/3 pi r^3, I = 2/5 m r^2.
  const std::array<PrimarySphere, 1> one{PrimarySphere{{0.3, -0.2, 0.1}, 0.7}};
  const auto r1 = grains_test::reference_moments(one, Eigen::Vector3d::Zero());
  CHECK(std::abs(r1.volume / ball_volume(0.7) - 1) < 1e-14);
  const Eigen::Matrix3d I1 = r1.inertia(1.0);
  CHECK((I1 - 0.4 * ball_volume(0.7) * 0.49 * Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <
        1e-14 * I1(0, 0));
  // Two overlapping balls: V = V1 + V2 - lens (MathWorld closed form).
  const std::array<PrimarySphere, 2> two{PrimarySphere{{0, 0, 0}, 1.0},
                                         PrimarySphere{{0.9, 0.6, -0.3}, 0.7}};
  const double D = two[1].center.norm();
  const auto r2 = grains_test::reference_moments(two, Eigen::Vector3d::Zero());
  const double v2 = ball_volume(1.0) + ball_volume(0.7) - lens_volume(1.0, 0.7, D);
  CHECK(std::abs(r2.volume / v2 - 1) < 1e-14);
  // Self-convergence: default (10 nodes, 1e-14) vs 16 nodes, pairwise and triple shapes.
  for (const auto& shape : {std::vector<PrimarySphere>(four_common.begin(), four_common.end()),
                            std::vector<PrimarySphere>(chain4.begin(), chain4.end())}) {
    const auto a = grains_test::reference_moments(shape, shape[0].center);
    const auto b = grains_test::reference_moments(shape, shape[0].center, 1e-14, 16);
    CHECK(std::abs(a.volume / b.volume - 1) < 1e-13);
    CHECK((a.inertia(1.0) - b.inertia(1.0)).cwiseAbs().maxCoeff() <
          1e-13 * b.inertia(1.0).diagonal().maxCoeff());
    CHECK(a.error_estimate < 1e-13);
  }
}

TEST_CASE("paper triplet: volume equals the closed form, method is exact", "[particle][mass]") {
  using namespace grains::shapes;
  const auto s = paper_triplet::spheres();
  const MassProperties p = grains::mass_properties(s, paper_triplet::density);
  const double a = paper_triplet::a, b = paper_triplet::b, d = paper_triplet::d;
  // Scene doc: V = 4 pi/3 (2a^3 + b^3) - pi (a+b-d)^2 (d^2 + 2ad - 3a^2 + 2bd + 6ab - 3b^2) / (6d).
  const double v = 4 * pi / 3 * (2 * a * a * a + b * b * b) -
                   pi * (a + b - d) * (a + b - d) *
                       (d * d + 2 * a * d - 3 * a * a + 2 * b * d + 6 * a * b - 3 * b * b) /
                       (6 * d);
  CHECK(p.method == MassMethod::exact_pairwise);
  CHECK(p.relative_error_bound == 0.0);
  CHECK(std::abs(p.volume / v - 1) < 1e-14);
  CHECK(std::abs(p.volume - 39.85e-21) < 0.005e-21);
  CHECK(std::abs(p.mass / (paper_triplet::density * v) - 1) < 1e-14);
}

TEST_CASE("paper triplet: mass, COM and inertia match independent integration",
          "[particle][mass]") {
  using namespace grains::shapes;
  const double rho = paper_triplet::density;
  const auto s = paper_triplet::spheres();
  const MassProperties p = grains::mass_properties(s, rho);
  const Eigen::Vector3d o = s[0].center;
  const auto r = grains_test::reference_moments(s, o);
  // The reference converges to < 1e-13 (test above); 1e-12 leaves room for rounding.
  REQUIRE(r.error_estimate < 1e-13);
  CHECK(std::abs(p.mass / (rho * r.volume) - 1) < 1e-12);
  const Errors e = errors(p, r.center_of_mass(o), r.volume, r.inertia(rho), s);
  CHECK(e.volume < 1e-12);
  CHECK(e.com < 1e-12);
  CHECK(e.inertia < 1e-12);
  // C2v: the COM lies on the symmetry (x) axis; the x-y plane is a mirror plane (I_xz = I_yz = 0).
  const double L = bounding_radius(s, p.center_of_mass);
  CHECK(std::abs(p.center_of_mass.y()) < 1e-14 * L);
  CHECK(std::abs(p.center_of_mass.z()) < 1e-14 * L);
  CHECK(std::abs(p.inertia(0, 2)) + std::abs(p.inertia(1, 2)) + std::abs(p.inertia(0, 1)) <
        1e-14 * p.inertia.diagonal().maxCoeff());
}

TEST_CASE("single sphere: 2/5 m r^2, exact", "[particle][mass]") {
  const std::array<PrimarySphere, 1> s{PrimarySphere{{1.5, -2.0, 0.25}, 0.3}};
  const double rho = 2500.0;
  const MassProperties p = grains::mass_properties(s, rho);
  const double m = rho * ball_volume(0.3);
  CHECK(p.method == MassMethod::exact_pairwise);
  CHECK(std::abs(p.mass / m - 1) < 1e-15);
  CHECK((p.center_of_mass - s[0].center).norm() < 1e-15 * 2.5);
  const Eigen::Matrix3d I = 0.4 * m * 0.09 * Eigen::Matrix3d::Identity();
  CHECK((p.inertia - I).cwiseAbs().maxCoeff() < 1e-15 * I(0, 0));
}

TEST_CASE("tangent spheres: the union is the plain sum (parallel-axis theorem)",
          "[particle][mass]") {
  // An L of three mutually tangent-in-chain spheres of different radii; masses and parallel-axis
  // sums written out independently.
  const std::array<PrimarySphere, 3> s{PrimarySphere{{0, 0, 0}, 1.0},
                                       PrimarySphere{{1.5, 0, 0}, 0.5},
                                       PrimarySphere{{0, 0, 1.75}, 0.75}};
  const double rho = 3.0;
  Eigen::Vector3d mc = Eigen::Vector3d::Zero();
  double M = 0;
  for (const auto& x : s) {
    M += rho * ball_volume(x.radius);
    mc += rho * ball_volume(x.radius) * x.center;
  }
  const Eigen::Vector3d com = mc / M;
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
  for (const auto& x : s) {
    const double m = rho * ball_volume(x.radius);
    const Eigen::Vector3d d = x.center - com;
    I += 0.4 * m * x.radius * x.radius * Eigen::Matrix3d::Identity() +
         m * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
  }
  for (int rotated = 0; rotated < 2; ++rotated) {
    // Rotated, |c_i - c_j| is r_i + r_j only to rounding: the connectivity slack must hold.
    std::mt19937_64 rng(7);
    const Eigen::Matrix3d R =
        rotated ? random_rotation(rng).toRotationMatrix() : Eigen::Matrix3d::Identity();
    const auto t = transformed(s, R, Eigen::Vector3d(0.1, 0.2, 0.3));
    const MassProperties p = grains::mass_properties(t, rho);
    CHECK(p.method == MassMethod::exact_pairwise);
    const Errors e =
        errors(p, R * com + Eigen::Vector3d(0.1, 0.2, 0.3), M / rho, R * I * R.transpose(), t);
    CHECK(e.volume < 1e-14);
    CHECK(e.com < 1e-14);
    CHECK(e.inertia < 1e-14);
  }
}

TEST_CASE("two overlapping spheres: lens closed form and independent integration",
          "[particle][mass]") {
  const std::array<PrimarySphere, 2> s{PrimarySphere{{0, 0, 0}, 1.0},
                                       PrimarySphere{{0.9, 0.6, -0.3}, 0.7}};
  const MassProperties p = grains::mass_properties(s, 1.0);
  const double v = ball_volume(1.0) + ball_volume(0.7) - lens_volume(1.0, 0.7, s[1].center.norm());
  CHECK(p.method == MassMethod::exact_pairwise);
  CHECK(std::abs(p.volume / v - 1) < 1e-14);
  const Errors e = against_reference(p, 1.0, s);
  CHECK(e.com < 1e-12);
  CHECK(e.inertia < 1e-12);
  // Deep overlap: a cap taller than a hemisphere on the small sphere (centre inside the big one).
  const std::array<PrimarySphere, 2> deep{PrimarySphere{{0, 0, 0}, 1.0},
                                          PrimarySphere{{0.45, 0.0, 0.2}, 0.6}};
  const MassProperties q = grains::mass_properties(deep, 1.0);
  const double vd =
      ball_volume(1.0) + ball_volume(0.6) - lens_volume(1.0, 0.6, deep[1].center.norm());
  CHECK(std::abs(q.volume / vd - 1) < 1e-14);
  const Errors f = against_reference(q, 1.0, deep);
  CHECK(f.com < 1e-12);
  CHECK(f.inertia < 1e-12);
}

TEST_CASE("a sphere inside another adds nothing", "[particle][mass]") {
  const double rho = 7.0;
  const PrimarySphere big{{0.2, 0.1, -0.4}, 1.0};
  const double m = rho * ball_volume(1.0);
  const Eigen::Matrix3d I = 0.4 * m * Eigen::Matrix3d::Identity();
  const auto check_is_big = [&](std::span<const PrimarySphere> s) {
    const MassProperties p = grains::mass_properties(s, rho);
    CHECK(p.method == MassMethod::exact_pairwise);
    CHECK(std::abs(p.mass / m - 1) < 1e-14);
    CHECK((p.center_of_mass - big.center).norm() < 1e-14);
    CHECK((p.inertia - I).cwiseAbs().maxCoeff() < 1e-14 * I(0, 0));
  };
  SECTION("strictly inside") {
    const std::array<PrimarySphere, 2> s{big, PrimarySphere{{0.5, 0.1, -0.2}, 0.4}};
    check_is_big(s);
  }
  SECTION("inside, listed first") {
    const std::array<PrimarySphere, 2> s{PrimarySphere{{0.5, 0.1, -0.2}, 0.4}, big};
    check_is_big(s);
  }
  SECTION("internally tangent") {
    const std::array<PrimarySphere, 2> s{big, PrimarySphere{{0.7, 0.1, -0.4}, 0.5}};
    check_is_big(s);
  }
  SECTION("identical duplicates") {
    const std::array<PrimarySphere, 3> s{big, big, big};
    check_is_big(s);
  }
  SECTION("nested inside a sphere that is inside another") {
    const std::array<PrimarySphere, 3> s{PrimarySphere{{0.3, 0.1, -0.4}, 0.2},
                                         PrimarySphere{{0.4, 0.1, -0.4}, 0.5}, big};
    check_is_big(s);
  }
  SECTION("contained sphere that also overlaps a third sphere") {
    // Points of the small sphere lie in three spheres, but dropping it first keeps the union
    // exact: the result must be that of {big, third}.
    const PrimarySphere third{{1.6, 0.1, -0.4}, 0.8};
    const std::array<PrimarySphere, 3> s{big, PrimarySphere{{0.8, 0.1, -0.4}, 0.15}, third};
    const MassProperties p = grains::mass_properties(s, rho);
    CHECK(p.method == MassMethod::exact_pairwise);
    const std::array<PrimarySphere, 2> pair{big, third};
    const Errors e = against_reference(p, rho, pair);
    CHECK(e.volume < 1e-12);
    CHECK(e.com < 1e-12);
    CHECK(e.inertia < 1e-12);
  }
}

TEST_CASE("three-sphere test agrees with brute-force minimisation", "[particle][mass]") {
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> pos(-1.0, 1.0), rad(0.2, 1.3);
  int shared = 0, not_shared = 0, contained = 0;
  for (int trial = 0; trial < 600; ++trial) {
    std::array<PrimarySphere, 3> s;
    for (auto& x : s) x = PrimarySphere{{pos(rng), pos(rng), pos(rng)}, rad(rng)};
    const double depth = triple_depth(s[0], s[1], s[2]);
    if (std::abs(depth) < 1e-9) continue;  // tangency to rounding: either answer is right
    const bool expected = depth < 0;
    for (int perm = 0; perm < 3; ++perm) {
      const bool got = grains::detail::mass::three_balls_share_interior(s[perm], s[(perm + 1) % 3],
                                                                        s[(perm + 2) % 3]);
      CHECK(got == expected);
    }
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (i != j && (s[i].center - s[j].center).norm() + s[i].radius < s[j].radius) ++contained;
    (expected ? shared : not_shared) += 1;
  }
  // The sample must exercise both answers and containment.
  CHECK(shared > 50);
  CHECK(not_shared > 50);
  CHECK(contained > 20);
}

TEST_CASE("pairwise overlaps without a common point stay exact", "[particle][mass]") {
  // Equilateral ring, side 1.9, radii 1: every pair overlaps by 0.1, but the circumcentre (the
  // best candidate by symmetry) is 1.9/sqrt(3) = 1.097 > 1 from each centre.
  const double h = 1.9 * std::sqrt(3.0) / 2;
  const std::array<PrimarySphere, 3> ring{PrimarySphere{{0, 0, 0}, 1.0},
                                          PrimarySphere{{1.9, 0, 0}, 1.0},
                                          PrimarySphere{{0.95, h, 0}, 1.0}};
  const MassProperties p = grains::mass_properties(ring, 1.0);
  CHECK(p.method == MassMethod::exact_pairwise);
  const Errors e = against_reference(p, 1.0, ring);
  CHECK(e.volume < 1e-12);
  CHECK(e.com < 1e-12);
  CHECK(e.inertia < 1e-12);
  // Side 1.7: circumradius 0.981 < 1, so a common region exists and the method must switch.
  const double h2 = 1.7 * std::sqrt(3.0) / 2;
  const std::array<PrimarySphere, 3> tight{PrimarySphere{{0, 0, 0}, 1.0},
                                           PrimarySphere{{1.7, 0, 0}, 1.0},
                                           PrimarySphere{{0.85, h2, 0}, 1.0}};
  const MassProperties q = grains::mass_properties(tight, 1.0);
  CHECK(q.method == MassMethod::numerical);
  const Errors f = against_reference(q, 1.0, tight);
  CHECK(f.volume <= q.relative_error_bound + 1e-13);
  CHECK(f.inertia <= q.relative_error_bound + 1e-13);
}

TEST_CASE("triple overlap: numerical, within its bound of the reference, bound tightens",
          "[particle][mass]") {
  const auto run = [](std::span<const PrimarySphere> s) {
    double previous = 1.0;
    for (const double tol : {1e-5, 1e-8, 1e-11}) {
      const MassProperties p = grains::mass_properties(s, 1000.0, {.relative_tolerance = tol});
      CHECK(p.method == MassMethod::numerical);
      CHECK(p.relative_error_bound <= tol);
      CHECK(p.relative_error_bound <= previous);
      previous = p.relative_error_bound;
      // The reference is good to < 1e-13 (self-convergence test).
      const Errors e = against_reference(p, 1000.0, s);
      CHECK(e.volume <= p.relative_error_bound + 1e-13);
      CHECK(e.com <= p.relative_error_bound + 1e-13);
      CHECK(e.inertia <= p.relative_error_bound + 1e-13);
    }
    const MassProperties d = grains::mass_properties(s, 1000.0);
    CHECK(d.relative_error_bound <= grains::MassPropertiesOptions{}.relative_tolerance);
  };
  SECTION("three spheres with a common region") { run(three_common); }
  SECTION("four-sphere clump") { run(four_common); }
  SECTION("small triplet angle: the small spheres overlap each other and the large one") {
    run(grains::shapes::sigma2v_triplet(0.1, 0.2, 0.225, 0.5));
  }
}

TEST_CASE("random clusters: the reported bound holds against the reference", "[particle][mass]") {
  // The bound is an a-posteriori estimate (sum of |Q16 - Q8|), so test it where it could fail:
  // random clusters of 3-6 spheres, every method and every normalised error.
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> pos(-1.0, 1.0), rad(0.3, 1.1);
  std::uniform_int_distribution<int> count(3, 6);
  int numerical = 0, exact = 0;
  while (numerical < 25 || exact < 5) {
    std::vector<PrimarySphere> s(static_cast<std::size_t>(count(rng)));
    for (auto& x : s) x = PrimarySphere{{pos(rng), pos(rng), pos(rng)}, rad(rng)};
    MassProperties p;
    try {
      p = grains::mass_properties(s, 1.0);
    } catch (const std::invalid_argument&) {
      continue;  // detached draw
    }
    ((p.method == MassMethod::numerical) ? numerical : exact) += 1;
    const Errors e = against_reference(p, 1.0, s);
    CHECK(e.volume <= p.relative_error_bound + 1e-13);
    CHECK(e.com <= p.relative_error_bound + 1e-13);
    CHECK(e.inertia <= p.relative_error_bound + 1e-13);
  }
}

TEST_CASE("exact and numerical methods agree where both apply", "[particle][mass]") {
  const auto triplet = grains::shapes::paper_triplet::spheres();
  for (const auto& s : {std::vector<PrimarySphere>(chain4.begin(), chain4.end()),
                        std::vector<PrimarySphere>(triplet.begin(), triplet.end())}) {
    const MassProperties e = grains::mass_properties(s, 1.0);
    const MassProperties n =
        grains::mass_properties(s, 1.0, {.relative_tolerance = 1e-12, .force_numerical = true});
    REQUIRE(e.method == MassMethod::exact_pairwise);
    REQUIRE(n.method == MassMethod::numerical);
    const Errors d = errors(n, e.center_of_mass, e.volume, e.inertia, s);
    CHECK(d.volume <= n.relative_error_bound);
    CHECK(d.com <= n.relative_error_bound);
    CHECK(d.inertia <= n.relative_error_bound);
  }
}

TEST_CASE("rotation and translation: COM moves, inertia turns as R I R^T", "[particle][mass]") {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> shift(-5.0, 5.0);
  const auto check = [&](std::span<const PrimarySphere> base, double tol) {
    const MassProperties p0 = grains::mass_properties(base, 1.0);
    const Eigen::Vector3d ev0 =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(p0.inertia).eigenvalues();
    // Shifts of a few body sizes: a shift of 5 m on a 1e-7 m body would itself perturb the
    // input by ~1e-8 of its size (the spacing of doubles near 5 m).
    const double L0 = bounding_radius(base, p0.center_of_mass);
    for (int k = 0; k < 5; ++k) {
      const Eigen::Matrix3d R = random_rotation(rng).toRotationMatrix();
      const Eigen::Vector3d t = L0 * Eigen::Vector3d(shift(rng), shift(rng), shift(rng));
      std::vector<PrimarySphere> s(base.begin(), base.end());
      for (auto& x : s) x.center = R * x.center + t;
      const MassProperties p = grains::mass_properties(s, 1.0);
      CHECK(p.method == p0.method);
      const Errors e =
          errors(p, R * p0.center_of_mass + t, p0.volume, R * p0.inertia * R.transpose(), s);
      const double allowed = tol + 2 * (p.relative_error_bound + p0.relative_error_bound);
      CHECK(e.volume <= allowed);
      CHECK(e.com <= allowed);
      CHECK(e.inertia <= allowed);
      const Eigen::Vector3d ev =
          Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(p.inertia).eigenvalues();
      CHECK((ev - ev0).cwiseAbs().maxCoeff() <= allowed * ev0.maxCoeff());
    }
  };
  check(grains::shapes::paper_triplet::spheres(), 1e-12);
  check(chain4, 1e-12);
  check(three_common, 1e-12);
}

TEST_CASE("scale: 1e-7 m and 1 m give the same dimensionless answers", "[particle][mass]") {
  const auto check = [](std::span<const PrimarySphere> unit) {
    std::vector<MassProperties> results;
    const std::array<double, 3> scales{1e-7, 1.0, 1e3};
    for (const double k : scales) {
      std::vector<PrimarySphere> s(unit.begin(), unit.end());
      for (auto& x : s) {
        x.center *= k;
        x.radius *= k;
      }
      results.push_back(grains::mass_properties(s, 1672.91));
    }
    for (std::size_t i = 1; i < results.size(); ++i) {
      const double k = scales[i] / scales[0];
      const MassProperties& a = results[0];
      const MassProperties& b = results[i];
      CHECK(a.method == b.method);
      CHECK(std::abs(b.volume / (a.volume * k * k * k) - 1) < 1e-12);
      CHECK((b.center_of_mass / scales[i] - a.center_of_mass / scales[0]).norm() < 1e-12);
      const Eigen::Matrix3d ia = a.inertia / std::pow(scales[0], 5);
      const Eigen::Matrix3d ib = b.inertia / std::pow(scales[i], 5);
      CHECK((ia - ib).cwiseAbs().maxCoeff() < 1e-12 * ia.diagonal().maxCoeff());
      CHECK(std::abs(a.relative_error_bound - b.relative_error_bound) <=
            1e-3 * a.relative_error_bound + 1e-15);
    }
  };
  const auto t = grains::shapes::sigma2v_triplet(1.0, 2.0, 2.25, 2 * pi / 3);
  check(t);
  check(four_common);
  // And the paper's own grain: I ~ 1e-30 kg m^2, nothing treated as zero.
  const MassProperties p =
      grains::mass_properties(grains::shapes::paper_triplet::spheres(), 1672.91);
  CHECK(p.inertia.diagonal().minCoeff() > 1e-31);
  CHECK(p.inertia.diagonal().maxCoeff() < 1e-29);
}

TEST_CASE("bad input throws with a message naming the culprit", "[particle][mass]") {
  using grains::mass_properties;
  const PrimarySphere ok{{0, 0, 0}, 1.0};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  CHECK_THROWS_AS(mass_properties({}, 1.0), std::invalid_argument);
  CHECK_THROWS_WITH(mass_properties({}, 1.0), contains("no spheres"));
  {
    const std::array<PrimarySphere, 3> s{ok, PrimarySphere{{0.5, 0, 0}, 1.0},
                                         PrimarySphere{{1, 0, 0}, -1.0}};
    CHECK_THROWS_AS(mass_properties(s, 1.0), std::invalid_argument);
    CHECK_THROWS_WITH(mass_properties(s, 1.0), contains("sphere 2") && contains("radius -1"));
  }
  {
    const std::array<PrimarySphere, 2> s{ok, PrimarySphere{{0.5, 0, 0}, 0.0}};
    CHECK_THROWS_WITH(mass_properties(s, 1.0), contains("sphere 1") && contains("radius 0"));
  }
  {
    const std::array<PrimarySphere, 2> s{PrimarySphere{{0, 0, 0}, nan}, ok};
    CHECK_THROWS_WITH(mass_properties(s, 1.0), contains("sphere 0") && contains("nan"));
  }
  {
    const std::array<PrimarySphere, 2> s{ok, PrimarySphere{{0.5, inf, 0}, 1.0}};
    CHECK_THROWS_WITH(mass_properties(s, 1.0),
                      contains("sphere 1") && contains("non-finite centre"));
  }
  const std::array<PrimarySphere, 1> one{ok};
  CHECK_THROWS_WITH(mass_properties(one, 0.0), contains("density 0"));
  CHECK_THROWS_WITH(mass_properties(one, -5.0), contains("density -5"));
  CHECK_THROWS_WITH(mass_properties(one, nan), contains("density nan"));
  CHECK_THROWS_WITH(mass_properties(one, 1.0, {.relative_tolerance = 0.0}),
                    contains("relative_tolerance 0"));
  {
    // 0-1 overlap, 2 is far away: sphere 2 is the detached one.
    const std::array<PrimarySphere, 3> s{ok, PrimarySphere{{1.5, 0, 0}, 1.0},
                                         PrimarySphere{{10, 0, 0}, 1.0}};
    CHECK_THROWS_AS(mass_properties(s, 1.0), std::invalid_argument);
    CHECK_THROWS_WITH(mass_properties(s, 1.0), contains("sphere 2") && contains("detached"));
  }
  {
    // A gap of one part in 1e6 of the radii is a gap.
    const std::array<PrimarySphere, 2> s{ok, PrimarySphere{{2.000002, 0, 0}, 1.0}};
    CHECK_THROWS_WITH(mass_properties(s, 1.0), contains("sphere 1") && contains("detached"));
  }
}

// Not run by default: prints the validation table quoted in docs/mass-properties.md.
//   build-particle/tests/grains_tests_core "[.report]"
TEST_CASE("validation report for docs/mass-properties.md", "[.report]") {
  using clock = std::chrono::steady_clock;
  const auto ms = [](clock::time_point a, clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  namespace pt = grains::shapes::paper_triplet;
  const auto t = pt::spheres();
  const double a = pt::a, b = pt::b, d = pt::d;
  const double v_closed = 4 * pi / 3 * (2 * a * a * a + b * b * b) -
                          pi * (a + b - d) * (a + b - d) *
                              (d * d + 2 * a * d - 3 * a * a + 2 * b * d + 6 * a * b - 3 * b * b) /
                              (6 * d);
  auto t0 = clock::now();
  const MassProperties ex = grains::mass_properties(t, pt::density);
  auto t1 = clock::now();
  const MassProperties nu = grains::mass_properties(
      t, pt::density, {.relative_tolerance = 1e-12, .force_numerical = true});
  auto t2 = clock::now();
  const Errors er = against_reference(ex, pt::density, t);
  const Errors en = errors(nu, ex.center_of_mass, ex.volume, ex.inertia, t);
  std::printf("paper triplet: V = %.15g m^3, closed form %.15g, rel diff %.2g\n", ex.volume,
              v_closed, ex.volume / v_closed - 1);
  std::printf("  m = %.15g kg, COM = (%.15g, %.3g, %.3g) m\n", ex.mass, ex.center_of_mass.x(),
              ex.center_of_mass.y(), ex.center_of_mass.z());
  std::printf("  I diag = (%.15g, %.15g, %.15g) kg m^2\n", ex.inertia(0, 0), ex.inertia(1, 1),
              ex.inertia(2, 2));
  std::printf("  exact vs reference: dV %.2g dCOM %.2g dI %.2g (%.3f ms)\n", er.volume, er.com,
              er.inertia, ms(t0, t1));
  std::printf(
      "  forced numerical (tol 1e-12) vs exact: dV %.2g dCOM %.2g dI %.2g, bound %.2g (%.3f ms)\n",
      en.volume, en.com, en.inertia, nu.relative_error_bound, ms(t1, t2));
  for (const auto& [name, s] :
       {std::pair{"three_common",
                  std::vector<PrimarySphere>(three_common.begin(), three_common.end())},
        std::pair{"four_common",
                  std::vector<PrimarySphere>(four_common.begin(), four_common.end())}}) {
    for (const double tol : {1e-6, 1e-8, 1e-10, 1e-12}) {
      const auto c0 = clock::now();
      const MassProperties p = grains::mass_properties(s, 1.0, {.relative_tolerance = tol});
      const auto c1 = clock::now();
      const Errors e = against_reference(p, 1.0, s);
      std::printf("%s tol %.0e: bound %.2g, true error max(dV, dCOM, dI) = %.2g (%.3f ms)\n", name,
                  tol, p.relative_error_bound, std::max({e.volume, e.com, e.inertia}), ms(c0, c1));
    }
  }
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> pos(-1.0, 1.0), rad(0.3, 1.1);
  std::uniform_int_distribution<int> count(3, 6);
  int n = 0;
  double worst = 0, worst_ratio = 0, slowest = 0;
  while (n < 150) {
    std::vector<PrimarySphere> s(static_cast<std::size_t>(count(rng)));
    for (auto& x : s) x = PrimarySphere{{pos(rng), pos(rng), pos(rng)}, rad(rng)};
    MassProperties p;
    const auto c0 = clock::now();
    try {
      p = grains::mass_properties(s, 1.0);
    } catch (const std::invalid_argument&) {
      continue;
    }
    slowest = std::max(slowest, ms(c0, clock::now()));
    if (p.method != MassMethod::numerical) continue;
    ++n;
    const Errors e = against_reference(p, 1.0, s);
    const double err = std::max({e.volume, e.com, e.inertia});
    worst = std::max(worst, err);
    worst_ratio = std::max(worst_ratio, err / p.relative_error_bound);
  }
  std::printf(
      "150 random numerical clusters (3-6 spheres), default tol: worst true error %.2g, "
      "worst error/bound %.3f, slowest call %.1f ms\n",
      worst, worst_ratio, slowest);
}

}  // namespace file_test_mass_properties
