// Spheres from another code grouped into bodies: the triplet's exact centre of mass from its
// sphere centres, for any rigid placement, and the mass-weighted rule; bad input refused.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <grains/analysis/external_packing.hpp>
#include <grains/shapes/sigma2v_triplet.hpp>
#include <random>
#include <vector>

#include "grains_test.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_external_packing {

TEST_CASE("the triplet's centre weights reproduce its centre of mass in any placement",
          "[analysis][external]") {
  const auto shape = grains::shapes::paper_triplet::spheres();
  const auto w = grains::analysis::centre_weights(shape);
  REQUIRE(w.size() == 3);
  CHECK(std::abs(w[0] + w[1] + w[2] - 1.0) <= 1e-15);
  CHECK(w[1] == Approx(w[2]).epsilon(1e-14));  // the two small spheres, mirror images
  // The union's centre lies on the symmetry axis between the large sphere and the small ones'
  // midpoint: inside the triangle, so all weights positive.
  CHECK(*std::min_element(w.begin(), w.end()) > 0.0);
  const grains::MassProperties mp = grains::mass_properties(shape, 1672.91);
  // Random rigid placements, spheres given out of order and interleaved between bodies.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1e-5);
  const int n = 20;
  std::vector<double> x, y, z, r;
  std::vector<long long> id;
  std::vector<Eigen::Vector3d> expected;
  for (int b = 0; b < n; ++b) {
    const Eigen::Quaterniond q = Eigen::Quaterniond::UnitRandom();
    const Eigen::Vector3d t(u(rng), u(rng), u(rng));
    expected.push_back(q * mp.center_of_mass + t);
    for (int k : {2, 0, 1}) {
      const Eigen::Vector3d c = q * shape[static_cast<std::size_t>(k)].center + t;
      x.push_back(c.x());
      y.push_back(c.y());
      z.push_back(c.z());
      r.push_back(shape[static_cast<std::size_t>(k)].radius);
      id.push_back(1000 - 7 * b);  // descending ids: bodies come out in ascending id
    }
  }
  const auto p = grains::analysis::group_into_bodies(x, y, z, r, id, {}, shape);
  REQUIRE(p.bodies.size() == static_cast<std::size_t>(n));
  REQUIRE(p.spheres.size() == static_cast<std::size_t>(3 * n));
  for (int b = 0; b < n; ++b) {
    const std::size_t k = static_cast<std::size_t>(n - 1 - b);  // ascending id
    CHECK(p.body_id[k] == 1000 - 7 * b);
    CHECK((p.bodies.position(k) - expected[static_cast<std::size_t>(b)]).norm() <= 1e-12 * 0.3e-6);
    for (std::size_t s = 3 * k; s < 3 * k + 3; ++s) CHECK(p.spheres.owner[s] == k);
  }
}

TEST_CASE("per-sphere masses give the mass-weighted centre; bad input is refused",
          "[analysis][external]") {
  const std::vector<double> x{0.0, 4e-7}, y{0.0, 0.0}, z{0.0, 0.0}, r{1e-7, 1e-7}, m{1e-17, 3e-17};
  const std::vector<long long> id{7, 7};
  const auto p = grains::analysis::group_into_bodies(x, y, z, r, id, m, {});
  REQUIRE(p.bodies.size() == 1);
  CHECK(p.bodies.x[0] == Approx(3e-7).epsilon(1e-15));
  CHECK(p.bodies.mass[0] == Approx(4e-17).epsilon(1e-15));
  CHECK_THROWS_WITH(grains::analysis::group_into_bodies(x, y, z, r, id, {}, {}),
                    grains_test::contains("neither a shape nor per-sphere masses"));
  const auto shape = grains::shapes::paper_triplet::spheres();
  CHECK_THROWS_WITH(grains::analysis::group_into_bodies(x, y, z, r, id, {}, shape),
                    grains_test::contains("body 7 has 2 spheres, the shape 3"));
  const std::vector<double> bad_r{1e-7, -1e-7};
  CHECK_THROWS_WITH(grains::analysis::group_into_bodies(x, y, z, bad_r, id, m, {}),
                    grains_test::contains("sphere 1 (body 7)"));
}

}  // namespace file_test_external_packing
