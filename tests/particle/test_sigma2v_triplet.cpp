// grains::shapes::sigma2v_triplet and the paper's constants.
#include <cmath>
#include <grains/particle/mass_properties.hpp>
#include <grains/shapes/sigma2v_triplet.hpp>
#include <limits>
#include <numbers>

#include "grains_test.hpp"

namespace file_test_sigma2v_triplet {

using grains_test::contains;
namespace shapes = grains::shapes;

TEST_CASE("sigma2v_triplet geometry", "[particle][shapes]") {
  const double a = 0.3, b = 0.7, d = 0.8, theta = 1.9;
  const auto s = shapes::sigma2v_triplet(a, b, d, theta);
  CHECK(s[0].center == Eigen::Vector3d::Zero());
  CHECK(s[0].radius == b);
  for (int i = 1; i < 3; ++i) {
    CHECK(s[i].radius == a);
    CHECK(std::abs(s[i].center.norm() - d) < 1e-15);
    CHECK(s[i].center.z() == 0.0);
    CHECK(s[i].center.x() > 0.0);
  }
  CHECK(s[1].center.x() == s[2].center.x());
  CHECK(s[1].center.y() == -s[2].center.y());
  CHECK(std::abs(std::acos(s[1].center.dot(s[2].center) / (d * d)) - theta) < 1e-14);
  // theta = pi: collinear, both small spheres on the y axis.
  const auto line = shapes::sigma2v_triplet(a, b, d, std::numbers::pi);
  CHECK(std::abs(line[1].center.x()) < 1e-15);
  CHECK(std::abs(line[1].center.y() - d) < 1e-15);
}

TEST_CASE("paper triplet constants", "[particle][shapes]") {
  namespace p = shapes::paper_triplet;
  CHECK(p::a == 0.1e-6);
  CHECK(p::b == 0.2e-6);
  CHECK(std::abs(p::d - 0.75 * (p::a + p::b)) < 1e-22);
  CHECK(std::abs(p::theta - 2 * std::numbers::pi / 3) < 1e-15);
  CHECK(p::density == 1672.91);
  const auto s = p::spheres();
  const auto t = shapes::sigma2v_triplet(p::a, p::b, p::d, p::theta);
  for (int i = 0; i < 3; ++i) {
    CHECK(s[i].center == t[i].center);
    CHECK(s[i].radius == t[i].radius);
  }
  // Scene doc: the two small spheres do not overlap each other.
  CHECK((s[1].center - s[2].center).norm() > 2 * p::a);
}

TEST_CASE("sigma2v_triplet rejects bad arguments", "[particle][shapes]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(shapes::sigma2v_triplet(-0.1, 0.2, 0.2, 1.0), std::invalid_argument);
  CHECK_THROWS_WITH(shapes::sigma2v_triplet(-0.1, 0.2, 0.2, 1.0),
                    contains("a (small radius) = -0.1"));
  CHECK_THROWS_WITH(shapes::sigma2v_triplet(0.1, nan, 0.2, 1.0),
                    contains("b (large radius) = nan"));
  CHECK_THROWS_WITH(shapes::sigma2v_triplet(0.1, 0.2, 0.0, 1.0), contains("d (bond length) = 0"));
  CHECK_THROWS_WITH(shapes::sigma2v_triplet(0.1, 0.2, 0.2, 0.0), contains("theta = 0"));
  CHECK_THROWS_WITH(shapes::sigma2v_triplet(0.1, 0.2, 0.2, 3.5), contains("theta = 3.5"));
  CHECK_THROWS_WITH(shapes::sigma2v_triplet(0.1, 0.2, 0.2, nan), contains("theta = nan"));
  CHECK_THROWS_WITH(shapes::sigma2v_triplet(0.1, 0.2, 0.31, 1.0),
                    contains("detached") && contains("d = 0.31"));
  // Touching is connected.
  CHECK_NOTHROW(shapes::sigma2v_triplet(0.1, 0.2, 0.3, 1.0));
}

TEST_CASE("sigma2v_triplet feeds mass_properties for any valid angle", "[particle][shapes]") {
  // Small angles make the small spheres overlap each other inside the large one: numerical.
  const auto narrow = shapes::sigma2v_triplet(0.1, 0.2, 0.225, 0.3);
  const grains::MassProperties p = grains::mass_properties(narrow, 1000.0);
  CHECK(p.method == grains::MassMethod::numerical);
  CHECK(p.relative_error_bound <= 1e-10);
  const auto wide = shapes::sigma2v_triplet(0.1, 0.2, 0.225, 2.0);
  CHECK(grains::mass_properties(wide, 1000.0).method == grains::MassMethod::exact_pairwise);
}

}  // namespace file_test_sigma2v_triplet
