// grains::Clump<N> and grains::Sphere: body frame at the COM on the principal axes.
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <grains/concepts/particle_shape.hpp>
#include <grains/particle/clump.hpp>
#include <grains/particle/sphere.hpp>
#include <grains/shapes/sigma2v_triplet.hpp>
#include <numbers>
#include <random>

#include "grains_test.hpp"
#include "reference_integration.hpp"

namespace file_test_clump {

using grains::Clump;
using grains::PrimarySphere;
using grains_test::contains;

static_assert(grains::ParticleShape<Clump<3>>, "Clump<3> must model ParticleShape");
static_assert(grains::ParticleShape<Clump<1>>, "Clump<1> must model ParticleShape");
static_assert(grains::ParticleShape<grains::Sphere>, "Sphere must model ParticleShape");
static_assert(!grains::ParticleShape<int>, "int must not model ParticleShape");
static_assert(Clump<3>::sphere_count == 3 && !Clump<3>::isotropic);
static_assert(grains::Sphere::sphere_count == 1 && grains::Sphere::isotropic);

namespace {

constexpr double pi = std::numbers::pi;

/// Checks every frame property of a clump built from `input` (any frame).
template <std::size_t N>
void check_frame(const Clump<N>& c, const std::array<PrimarySphere, N>& input, double density) {
  const Eigen::Matrix3d R = c.body_to_input().toRotationMatrix();
  CHECK(std::abs(R.determinant() - 1.0) < 1e-14);
  CHECK((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-14);

  const Eigen::Vector3d& I = c.principal_moments();
  CHECK(I(0) <= I(1));
  CHECK(I(1) <= I(2));
  const Eigen::Matrix3d& Iin = c.mass_properties().inertia;
  const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(Iin).eigenvalues();
  CHECK((I - ev).cwiseAbs().maxCoeff() < 1e-13 * I.maxCoeff());
  const Eigen::Matrix3d Ibody = R.transpose() * Iin * R;
  Eigen::Matrix3d off = Ibody;
  off.diagonal().setZero();
  CHECK(off.cwiseAbs().maxCoeff() < 1e-13 * I.maxCoeff());
  CHECK((Ibody.diagonal() - I).cwiseAbs().maxCoeff() < 1e-13 * I.maxCoeff());

  double L = 0, rmin = input[0].radius, rmax = input[0].radius;
  for (std::size_t i = 0; i < N; ++i) {
    const Eigen::Vector3d back = R * c.body_spheres()[i].center + c.center_of_mass_input();
    L = std::max(L, (input[i].center - c.center_of_mass_input()).norm() + input[i].radius);
    CHECK((back - input[i].center).norm() < 1e-13 * (input[i].center.norm() + input[i].radius));
    CHECK(c.body_spheres()[i].radius == input[i].radius);
    rmin = std::min(rmin, input[i].radius);
    rmax = std::max(rmax, input[i].radius);
  }
  CHECK(std::abs(c.bounding_radius() - L) < 1e-13 * L);
  CHECK(c.min_sphere_radius() == rmin);
  CHECK(c.max_sphere_radius() == rmax);
  CHECK(std::abs(c.mass() - density * c.volume()) <= 1e-15 * c.mass());

  // In the body frame the same spheres have their COM at the origin and a diagonal inertia.
  const grains::MassProperties b = grains::mass_properties(c.body_spheres(), density);
  CHECK(b.center_of_mass.norm() < 1e-13 * L);
  CHECK((b.inertia - Eigen::Matrix3d(I.asDiagonal())).cwiseAbs().maxCoeff() < 1e-13 * I.maxCoeff());
}

}  // namespace

TEST_CASE("Clump<3> of the paper triplet in a rotated, translated frame", "[particle][clump]") {
  using namespace grains::shapes;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 4; ++k) {
    const Eigen::Matrix3d Q =
        Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
    const Eigen::Vector3d t = 1e-6 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    auto s = paper_triplet::spheres();
    for (auto& x : s) x.center = Q * x.center + t;
    const Clump<3> c(s, paper_triplet::density);
    check_frame(c, s, paper_triplet::density);
    // Principal moments against the independent integration's eigenvalues.
    const auto r = grains_test::reference_moments(s, s[0].center);
    const Eigen::Vector3d ev =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(r.inertia(paper_triplet::density))
            .eigenvalues();
    CHECK((c.principal_moments() - ev).cwiseAbs().maxCoeff() < 1e-12 * ev.maxCoeff());
    CHECK(std::abs(c.mass() / (paper_triplet::density * r.volume) - 1) < 1e-12);
  }
}

TEST_CASE("Clump<3> triplet axes follow its C2v symmetry", "[particle][clump]") {
  using namespace grains::shapes;
  const auto s = paper_triplet::spheres();
  const Clump<3> c(s, paper_triplet::density);
  const Eigen::Matrix3d R = c.body_to_input().toRotationMatrix();
  // Each principal axis is the symmetry axis x, the in-plane normal y or the plane normal z.
  for (int j = 0; j < 3; ++j) CHECK(R.col(j).cwiseAbs().maxCoeff() > 1 - 1e-14);
  // The plane normal carries the largest moment (perpendicular-axis theorem: I_z = I_x + I_y
  // of a flat body; for a thick one it is still the largest).
  CHECK(std::abs(R.col(2).z()) > 1 - 1e-14);
}

TEST_CASE("Clump with repeated principal moments keeps an orthonormal right-handed frame",
          "[particle][clump]") {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Matrix3d Q =
      Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
  SECTION("one sphere: three equal moments") {
    const std::array<PrimarySphere, 1> s{PrimarySphere{Eigen::Vector3d(0.3, 0.2, 0.1), 0.5}};
    const Clump<1> c(s, 2.0);
    check_frame(c, s, 2.0);
    const double m = 2.0 * 4.0 / 3.0 * pi * 0.125;
    CHECK(
        (c.principal_moments() - Eigen::Vector3d::Constant(0.4 * m * 0.25)).cwiseAbs().maxCoeff() <
        1e-14 * m);
    CHECK(c.body_spheres()[0].center.norm() < 1e-15);
  }
  SECTION("two equal spheres: axisymmetric, two equal moments") {
    std::array<PrimarySphere, 2> s{PrimarySphere{Eigen::Vector3d(-0.4, 0, 0), 1.0},
                                   PrimarySphere{Eigen::Vector3d(0.4, 0, 0), 1.0}};
    for (auto& x : s) x.center = Q * x.center;
    const Clump<2> c(s, 1.0);
    check_frame(c, s, 1.0);
    const Eigen::Matrix3d R = c.body_to_input().toRotationMatrix();
    // The bond carries the smallest moment.
    CHECK(std::abs(std::abs(R.col(0).dot(Q.col(0))) - 1) < 1e-13);
    CHECK(std::abs(c.principal_moments()(1) - c.principal_moments()(2)) <
          1e-13 * c.principal_moments()(2));
  }
}

TEST_CASE("Clump at 1e-7 m and at 1 m: same dimensionless frame and moments", "[particle][clump]") {
  const auto unit = grains::shapes::sigma2v_triplet(1.0, 2.0, 2.25, 2 * pi / 3);
  auto tiny = unit;
  for (auto& x : tiny) {
    x.center *= 1e-7;
    x.radius *= 1e-7;
  }
  const Clump<3> a(unit, 1672.91), b(tiny, 1672.91);
  check_frame(b, tiny, 1672.91);
  CHECK((a.principal_moments() - b.principal_moments() / 1e-35).cwiseAbs().maxCoeff() <
        1e-12 * a.principal_moments().maxCoeff());
  CHECK(std::abs(a.bounding_radius() - b.bounding_radius() / 1e-7) < 1e-12 * a.bounding_radius());
  for (std::size_t i = 0; i < 3; ++i)
    CHECK((a.body_spheres()[i].center - b.body_spheres()[i].center / 1e-7).norm() < 1e-12);
}

TEST_CASE("Clump rejects bad input", "[particle][clump]") {
  const std::array<PrimarySphere, 2> two{PrimarySphere{{0, 0, 0}, 1.0},
                                         PrimarySphere{{1, 0, 0}, 1.0}};
  CHECK_THROWS_AS(Clump<3>(two, 1.0), std::invalid_argument);
  CHECK_THROWS_WITH(Clump<3>(two, 1.0), contains("got 2 spheres") && contains("exactly 3"));
  CHECK_THROWS_WITH(Clump<2>(two, -1.0), contains("density -1"));
  const std::array<PrimarySphere, 2> apart{PrimarySphere{{0, 0, 0}, 1.0},
                                           PrimarySphere{{5, 0, 0}, 1.0}};
  CHECK_THROWS_WITH(Clump<2>(apart, 1.0), contains("sphere 1") && contains("detached"));
}

TEST_CASE("Sphere: 2/5 m r^2, body sphere at the origin", "[particle][sphere]") {
  const grains::Sphere s(0.2e-6, 1672.91);
  const double m = 1672.91 * 4.0 / 3.0 * pi * std::pow(0.2e-6, 3);
  CHECK(std::abs(s.mass() / m - 1) < 1e-15);
  CHECK(std::abs(s.volume() / (4.0 / 3.0 * pi * std::pow(0.2e-6, 3)) - 1) < 1e-15);
  for (int k = 0; k < 3; ++k)
    CHECK(std::abs(s.principal_moments()(k) / (0.4 * m * 0.04e-12) - 1) < 1e-15);
  CHECK(s.body_spheres()[0].center == Eigen::Vector3d::Zero());
  CHECK(s.body_spheres()[0].radius == 0.2e-6);
  CHECK(s.bounding_radius() == 0.2e-6);
  CHECK(s.max_sphere_radius() == 0.2e-6);
  CHECK(s.min_sphere_radius() == 0.2e-6);
  CHECK(s.body_to_input().coeffs() == Eigen::Quaterniond::Identity().coeffs());
  CHECK(s.center_of_mass_input() == Eigen::Vector3d::Zero());
  // Same numbers as the general routine on one sphere.
  const std::array<PrimarySphere, 1> one{PrimarySphere{Eigen::Vector3d::Zero(), 0.2e-6}};
  const grains::MassProperties p = grains::mass_properties(one, 1672.91);
  CHECK(std::abs(p.inertia(0, 0) / s.principal_moments()(0) - 1) < 1e-15);

  CHECK_THROWS_WITH(grains::Sphere(-1.0, 1.0), contains("radius -1"));
  CHECK_THROWS_WITH(grains::Sphere(1.0, 0.0), contains("density 0"));
  CHECK_THROWS_WITH(grains::Sphere(std::numeric_limits<double>::infinity(), 1.0),
                    contains("radius inf"));
}

}  // namespace file_test_clump
