// Coordination number and sphere-contact count: the FCC lattice (z = 12) and brute force on random
// multi-sphere bodies.
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <grains/analysis/coordination.hpp>
#include <random>
#include <set>
#include <utility>

#include "grains_test.hpp"
#include "lattices.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_coordination {

using grains::analysis::AxisBox;

namespace {
/// n triplets of the paper's shape (spheres 0.2 and 0.1 µm, bonds 0.225 µm) at random centres
/// in [0, L)^3 with random orientations; body i's spheres stored at 3i .. 3i+2, or with
/// `reversed` at 3(n-1-i) .. (the spheres in the reverse of their bodies' order).
struct Scene {
  grains::SphereArrays spheres;
  grains::BodyArrays bodies;
};
Scene random_triplets(int n, double L, std::uint64_t seed, bool reversed) {
  Scene scene;
  grains::SphereArrays& s = scene.spheres;
  grains::BodyArrays& bodies = scene.bodies;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double d = 0.225e-6;
  s.resize(static_cast<std::size_t>(3 * n));
  bodies.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d c(L * u(rng), L * u(rng), L * u(rng));
    const Eigen::Quaterniond q = Eigen::Quaterniond::UnitRandom();
    bodies.set_position(static_cast<std::size_t>(i), c);
    const Eigen::Vector3d off[3] = {
        {0, 0, 0}, {d * 0.5, d * std::sqrt(0.75), 0}, {d * 0.5, -d * std::sqrt(0.75), 0}};
    for (int k = 0; k < 3; ++k) {
      const auto at = static_cast<std::size_t>(3 * (reversed ? n - 1 - i : i) + k);
      const Eigen::Vector3d p = c + q * off[k];
      s.x[at] = p.x(), s.y[at] = p.y(), s.z[at] = p.z();
      s.radius[at] = k == 0 ? 0.2e-6 : 0.1e-6;
      s.owner[at] = static_cast<std::uint32_t>(i);
    }
  }
  return scene;
}
}  // namespace

TEST_CASE("FCC lattice: z = 12 in the interior at nearest-neighbour contact",
          "[analysis][coordination]") {
  const double a_nn = 0.4e-6, A = a_nn * std::sqrt(2.0);
  grains::SphereArrays s;
  grains::BodyArrays b;
  grains_test::single_sphere_bodies(grains_test::fcc_sites(6, A), 0.5 * a_nn, s, b);
  // Touch threshold 2 r + 0.15 µm = 0.55 µm: above a_nn = 0.4 µm, below the second shell A = 0.566
  // µm.
  const AxisBox interior{Eigen::Vector3d::Constant(0.9 * A), Eigen::Vector3d::Constant(4.1 * A)};
  const auto res = grains::analysis::mean_coordination(s, b, interior, {.contact_offset = 0.15e-6});
  std::size_t inside = 0;
  for (std::size_t i = 0; i < b.size(); ++i) inside += interior.contains(b.x[i], b.y[i], b.z[i]);
  CHECK(res.bodies == inside);
  CHECK(inside > 100);
  CHECK(res.mean == 12.0);
  // The whole block includes surface sites with fewer partners.
  const AxisBox all{Eigen::Vector3d::Constant(-A), Eigen::Vector3d::Constant(7 * A)};
  const auto whole = grains::analysis::mean_coordination(s, b, all);
  CHECK(whole.bodies == s.size());
  CHECK(whole.mean < 12.0);
  // Radii 0.18 µm leave a 0.04 µm gap: an offset of 0.03 µm does not bridge it, 0.05 µm does.
  grains::SphereArrays shrunk = s;
  for (auto& r : shrunk.radius) r = 0.45 * a_nn;
  CHECK(
      grains::analysis::mean_coordination(shrunk, b, interior, {.contact_offset = 0.03e-6}).mean ==
      0.0);
  CHECK(
      grains::analysis::mean_coordination(shrunk, b, interior, {.contact_offset = 0.05e-6}).mean ==
      12.0);
}

TEST_CASE("coordination and sphere contacts of random triplets equal brute force over sphere pairs",
          "[analysis][coordination]") {
  const int n = 150;
  const double L = 3e-6;
  const auto [s, bodies] = random_triplets(n, L, 99, false);
  const double offset = 0.15e-6;
  std::set<std::pair<int, int>> touching;
  std::size_t sphere_pairs = 0, overlapping_pairs = 0;  // p < q, of different bodies
  for (std::size_t p = 0; p < s.size(); ++p)
    for (std::size_t q = 0; q < s.size(); ++q) {
      if (s.owner[p] == s.owner[q]) continue;
      const double lim = s.radius[p] + s.radius[q] + offset,
                   d2 = (s.position(p) - s.position(q)).squaredNorm();
      if (d2 < lim * lim) {
        touching.insert({static_cast<int>(s.owner[p]), static_cast<int>(s.owner[q])});
        sphere_pairs += p < q;
      }
      const double r = s.radius[p] + s.radius[q];
      overlapping_pairs += p < q && d2 < r * r;
    }
  CHECK(grains::analysis::sphere_contacts(s, {.contact_offset = offset}) == sphere_pairs);
  CHECK(grains::analysis::sphere_contacts(s, {.contact_offset = 0.0}) == overlapping_pairs);
  CHECK(overlapping_pairs > 10);
  CHECK(sphere_pairs > overlapping_pairs);
  std::vector<std::uint32_t> brute(n, 0);
  for (const auto& [i, j] : touching) ++brute[static_cast<std::size_t>(i)];
  const auto fast = grains::analysis::coordination_numbers(s, n, {.contact_offset = offset});
  REQUIRE(fast.size() == brute.size());
  for (int i = 0; i < n; ++i)
    CHECK(fast[static_cast<std::size_t>(i)] == brute[static_cast<std::size_t>(i)]);
  // Centre bodies in the middle half only.
  const AxisBox mid{Eigen::Vector3d::Constant(0.25 * L), Eigen::Vector3d::Constant(0.75 * L)};
  double sum = 0;
  std::size_t cnt = 0;
  for (int i = 0; i < n; ++i)
    if (mid.contains(bodies.x[i], bodies.y[i], bodies.z[i])) {
      sum += brute[static_cast<std::size_t>(i)];
      ++cnt;
    }
  const auto res = grains::analysis::mean_coordination(s, bodies, mid, {.contact_offset = offset});
  CHECK(res.bodies == cnt);
  CHECK(res.mean == sum / static_cast<double>(cnt));
}

TEST_CASE("coordination in parts: consecutive body ranges add up to the whole, walls and all",
          "[analysis][coordination]") {
  // Random triplets whose spheres are stored in the reverse of their bodies' order (the parts
  // then visit the spheres body by body, not in storage order), z with walls and partners in the
  // region: the parts of any split into consecutive ranges add up to the one pass's result, and
  // each part counts its own range's bodies as the one pass does.
  const int n = 120;
  const double L = 2.5e-6;
  const auto [s, bodies] = random_triplets(n, L, 5, true);
  const AxisBox box{Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(L)};
  const AxisBox mid{Eigen::Vector3d::Constant(0.05 * L), Eigen::Vector3d::Constant(0.95 * L)};
  const grains::analysis::CoordinationOptions o{
      .contact_offset = 0.1e-6, .walls = box, .partners_in_region = true};
  const auto whole = grains::analysis::mean_coordination(s, bodies, mid, o);
  REQUIRE(whole.bodies > 20);
  CHECK(whole.wall_partner_sum > 0);
  const auto all = grains::analysis::coordination_numbers(
      s, n, {.contact_offset = o.contact_offset, .walls = box});
  for (const std::vector<std::size_t>& cuts :
       {std::vector<std::size_t>{0, 60, 120}, {0, 1, 1, 37, 90, 119, 120}, {0, 120}}) {
    grains::analysis::CoordinationResult sum;
    std::size_t walls_left = whole.wall_partner_sum;
    for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
      const auto part =
          grains::analysis::mean_coordination_of(s, bodies, mid, o, cuts[k], cuts[k + 1]);
      std::size_t inside = 0;
      for (std::size_t b = cuts[k]; b < cuts[k + 1]; ++b)
        inside += mid.contains(bodies.x[b], bodies.y[b], bodies.z[b]);
      CHECK(part.bodies == inside);
      CHECK(part.wall_partner_sum <= walls_left);
      walls_left -= part.wall_partner_sum;
      sum = sum + part;
    }
    CHECK(sum.bodies == whole.bodies);
    CHECK(sum.partner_sum == whole.partner_sum);
    CHECK(sum.wall_partner_sum == whole.wall_partner_sum);
    CHECK(sum.mean == whole.mean);
  }
  // Partners anywhere: a one-body range counts that body's partners and walls, as
  // coordination_numbers does.
  const grains::analysis::CoordinationOptions anywhere{.contact_offset = o.contact_offset,
                                                       .walls = box};
  for (std::size_t b = 0; b < static_cast<std::size_t>(n); ++b) {
    const auto one = grains::analysis::mean_coordination_of(s, bodies, box, anywhere, b, b + 1);
    CHECK(one.bodies == 1);
    CHECK(one.partner_sum == all[b]);
  }
}

TEST_CASE("coordination refuses bad input", "[analysis][coordination]") {
  grains::SphereArrays s;
  grains::BodyArrays b;
  grains_test::single_sphere_bodies({{0, 0, 0}, {1e-6, 0, 0}}, 0.1e-6, s, b);
  CHECK_THROWS_WITH(grains::analysis::coordination_numbers(s, 2, {.contact_offset = -1e-9}),
                    grains_test::contains("contact_offset"));
  CHECK_THROWS_WITH(grains::analysis::sphere_contacts(s, {.contact_offset = -1e-9}),
                    grains_test::contains("contact_offset = -1e-09 m"));
  s.owner[1] = 5;
  CHECK_THROWS_WITH(grains::analysis::coordination_numbers(s, 2), grains_test::contains("owner"));
  // A BodyArrays filled by hand with a short array is refused, naming it (was: read out of bounds).
  s.owner[1] = 1;
  b.z.resize(1);
  const AxisBox all{Eigen::Vector3d::Constant(-1e-6), Eigen::Vector3d::Constant(2e-6)};
  CHECK_THROWS_WITH(grains::analysis::mean_coordination(s, b, all),
                    grains_test::contains("BodyArrays::z has 1 entries, x has 2"));
}

}  // namespace file_test_coordination
