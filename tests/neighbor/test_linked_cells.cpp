// LinkedCells and BruteForceNeighbors against an independent O(n^2) pair set written here, on
// random polydisperse clump configurations, before and after many moves and rebuilds.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <grains/concepts/neighbor_search.hpp>
#include <grains/neighbor/brute_force.hpp>
#include <grains/neighbor/linked_cells.hpp>
#include <limits>
#include <random>
#include <vector>

#include "grains_test.hpp"

namespace file_test_linked_cells {

using namespace grains;

static_assert(BodyNeighborSearch<LinkedCells>);
static_assert(BodyNeighborSearch<BruteForceNeighbors>);
static_assert(NeighborSearch<LinkedCells>);
static_assert(!NeighborSearch<int>);
static_assert(!BodyNeighborSearch<int>);

namespace {

/// Spheres of `bodies` clumps of 1–3 spheres (contiguous owners), radii in [r0, ratio r0], each
/// clump's spheres within a radius of one another, clump centres uniform in a cube of edge L.
SphereArrays random_spheres(std::mt19937_64& rng, std::size_t bodies, double r0, double ratio,
                            double L, double offset) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::uniform_int_distribution<int> count(1, 3);
  SphereArrays s;
  std::vector<double> x, y, z, r;
  std::vector<std::uint32_t> o;
  for (std::size_t b = 0; b < bodies; ++b) {
    const double cx = offset + L * u(rng), cy = offset + L * u(rng), cz = -offset + L * u(rng);
    const int k = count(rng);
    for (int m = 0; m < k; ++m) {
      const double rad = r0 * (1.0 + (ratio - 1.0) * u(rng));
      x.push_back(cx + rad * (u(rng) - 0.5));
      y.push_back(cy + rad * (u(rng) - 0.5));
      z.push_back(cz + rad * (u(rng) - 0.5));
      r.push_back(rad);
      o.push_back(static_cast<std::uint32_t>(b));
    }
  }
  s.resize(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    s.x[i] = x[i];
    s.y[i] = y[i];
    s.z[i] = z[i];
    s.radius[i] = r[i];
    s.owner[i] = o[i];
  }
  return s;
}

double dist(const SphereArrays& s, std::size_t i, std::size_t j) {
  return std::sqrt((s.x[i] - s.x[j]) * (s.x[i] - s.x[j]) + (s.y[i] - s.y[j]) * (s.y[i] - s.y[j]) +
                   (s.z[i] - s.z[j]) * (s.z[i] - s.z[j]));
}

/// The reference: every i < j of different owners with |x_i - x_j| < r_i + r_j + margin.
/// Pairs within a relative 1e-12 of the threshold are reported in `ties` so that the comparison
/// does not depend on the last bit of a square root (they never occur in practice).
std::vector<SpherePair> reference_pairs(const SphereArrays& s, double margin,
                                        std::size_t* ties = nullptr) {
  std::vector<SpherePair> out;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      if (s.owner[i] == s.owner[j]) continue;
      const double reach = s.radius[i] + s.radius[j] + margin;
      const double d = dist(s, i, j);
      if (ties && std::fabs(d - reach) <= 1e-12 * reach) ++*ties;
      if (d < reach) out.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)});
    }
  return out;
}

bool sorted_strict(std::span<const SpherePair> p) {
  for (std::size_t k = 1; k < p.size(); ++k)
    if (!(p[k - 1].i < p[k].i || (p[k - 1].i == p[k].i && p[k - 1].j < p[k].j))) return false;
  return true;
}

bool contains_pair(std::span<const SpherePair> p, SpherePair q) {
  return std::binary_search(p.begin(), p.end(), q, [](const SpherePair& a, const SpherePair& b) {
    return a.i != b.i ? a.i < b.i : a.j < b.j;
  });
}

std::vector<SpherePair> as_vector(std::span<const SpherePair> p) { return {p.begin(), p.end()}; }

struct Scale {
  double r0, offset;
};

}  // namespace

TEST_CASE("linked cells give exactly the brute-force sphere pairs", "[neighbor]") {
  std::mt19937_64 rng(12345);
  for (const Scale sc : {Scale{1.0, 0.0}, Scale{1e-7, 0.0}, Scale{1e-7, 3e-5}, Scale{2.5, -40.0}}) {
    for (const double density : {0.02, 0.3, 1.5}) {  // clumps per (2 r0)^3 ... dilute to packed
      const std::size_t bodies = 400;
      const double L = 2.0 * sc.r0 * std::cbrt(bodies / density);
      SphereArrays s = random_spheres(rng, bodies, sc.r0, 5.0, L, sc.offset);
      const double skin = 0.3 * sc.r0;
      for (const double gap : {0.0, 0.7 * sc.r0}) {
        std::size_t ties = 0;
        const auto ref = reference_pairs(s, gap + skin, &ties);
        REQUIRE(ties == 0);
        LinkedCells direct{VerletSkin{.skin = skin}, SphereSearch::direct};
        LinkedCells through{VerletSkin{.skin = skin}, SphereSearch::through_bodies};
        LinkedCells fine{VerletSkin{.skin = skin}, SphereSearch::direct, 2};
        LinkedCells finer{VerletSkin{.skin = skin}, SphereSearch::through_bodies, 3};
        BruteForceNeighbors brute{VerletSkin{.skin = skin}};
        direct.rebuild(s, gap);
        through.rebuild(s, gap);
        fine.rebuild(s, gap);
        finer.rebuild(s, gap);
        brute.rebuild(s, gap);
        INFO("r0 = " << sc.r0 << ", density = " << density << ", gap = " << gap);
        REQUIRE(!ref.empty());
        REQUIRE(as_vector(direct.pairs()) == ref);
        REQUIRE(as_vector(through.pairs()) == ref);
        REQUIRE(as_vector(fine.pairs()) == ref);
        REQUIRE(as_vector(finer.pairs()) == ref);
        REQUIRE(as_vector(brute.pairs()) == ref);
        REQUIRE(sorted_strict(direct.pairs()));
      }
    }
  }
}

TEST_CASE("a rebuild on several threads lists exactly the brute-force pairs",
          "[neighbor][threads]") {
  // Enough spheres and bodies for several pieces of the threaded scan and of the expansion
  // through bodies (pieces of 2048 points and 1024 bodies); the lists must equal the reference,
  // so they cannot depend on the thread count.
  std::mt19937_64 rng(777);
  const std::size_t bodies = 5000;
  const double r0 = 1e-7, L = 2.0 * r0 * std::cbrt(bodies / 0.3);
  SphereArrays s = random_spheres(rng, bodies, r0, 5.0, L, 0.0);
  REQUIRE(s.size() > 2 * 2048);
  const double skin = 0.3 * r0;
  const auto ref = reference_pairs(s, skin, nullptr);
  REQUIRE(!ref.empty());
  for (const SphereSearch search : {SphereSearch::direct, SphereSearch::through_bodies})
    for (const int threads : {1, 2, 3}) {
      LinkedCells cells{VerletSkin{.skin = skin}, search};
      cells.set_threads(threads);
      cells.rebuild(s, 0.0);
      INFO("threads " << threads << ", search "
                      << (search == SphereSearch::direct ? "direct" : "through bodies"));
      REQUIRE(as_vector(cells.pairs()) == ref);
    }
  LinkedCells cells;
  REQUIRE_THROWS_WITH(cells.set_threads(0), grains_test::contains(">= 1"));
}

TEST_CASE("through_bodies handles owners that are not contiguous", "[neighbor]") {
  std::mt19937_64 rng(7);
  SphereArrays s = random_spheres(rng, 300, 1.0, 4.0, 25.0, 0.0);
  std::uniform_int_distribution<std::uint32_t> any(0, 120);
  for (auto& o : s.owner) o = any(rng);  // scattered owners, some bodies empty
  LinkedCells through{VerletSkin{.skin = 0.2}, SphereSearch::through_bodies};
  LinkedCells direct{VerletSkin{.skin = 0.2}, SphereSearch::direct};
  through.rebuild(s, 0.0);
  direct.rebuild(s, 0.0);
  const auto ref = reference_pairs(s, 0.2);
  REQUIRE(!ref.empty());
  REQUIRE(as_vector(through.pairs()) == ref);
  REQUIRE(as_vector(direct.pairs()) == ref);
}

TEST_CASE("Verlet guarantee holds over many moves; rebuilds happen exactly when needed",
          "[neighbor]") {
  for (const double r0 : {1.0, 1e-7}) {
    std::mt19937_64 rng(99);
    std::normal_distribution<double> g(0.0, 1.0);
    SphereArrays s = random_spheres(rng, 150, r0, 5.0, 2.0 * r0 * std::cbrt(150 / 0.8), 0.0);
    const double skin = 0.4 * r0;
    LinkedCells cells{VerletSkin{.skin = skin}, SphereSearch::direct};
    LinkedCells through{VerletSkin{.skin = skin}, SphereSearch::through_bodies};
    BruteForceNeighbors brute{VerletSkin{.skin = skin}};
    REQUIRE(cells.needs_rebuild(s));  // never built
    cells.rebuild(s, 0.0);
    through.rebuild(s, 0.0);
    brute.rebuild(s, 0.0);
    std::vector<double> x0(s.x.begin(), s.x.end()), y0(s.y.begin(), s.y.end()),
        z0(s.z.begin(), s.z.end());
    int rebuilds = 0, moves = 200;
    for (int step = 0; step < moves; ++step) {
      // Each clump moves rigidly by a random step of ~0.01 r0 per axis, like a DEM step.
      std::vector<double> d(3 * (s.owner.back() + 1));
      for (double& v : d) v = 0.01 * r0 * g(rng);
      for (std::size_t i = 0; i < s.size(); ++i) {
        s.x[i] += d[3 * s.owner[i]];
        s.y[i] += d[3 * s.owner[i] + 1];
        s.z[i] += d[3 * s.owner[i] + 2];
      }
      double max_move = 0.0;
      for (std::size_t i = 0; i < s.size(); ++i)
        max_move = std::max(max_move, std::hypot(s.x[i] - x0[i], s.y[i] - y0[i], s.z[i] - z0[i]));
      const bool expect = max_move > 0.5 * skin;
      // Displacements within 1e-9 of the threshold would make the expectation rounding-dependent.
      REQUIRE(std::fabs(max_move - 0.5 * skin) > 1e-9 * skin);
      REQUIRE(cells.needs_rebuild(s) == expect);
      REQUIRE(brute.needs_rebuild(s) == expect);
      REQUIRE(through.needs_rebuild(s) == expect);
      if (expect) {
        ++rebuilds;
        cells.rebuild(s, 0.0);
        through.rebuild(s, 0.0);
        brute.rebuild(s, 0.0);
        x0.assign(s.x.begin(), s.x.end());
        y0.assign(s.y.begin(), s.y.end());
        z0.assign(s.z.begin(), s.z.end());
        const auto ref = reference_pairs(s, skin);
        REQUIRE(as_vector(cells.pairs()) == ref);
        REQUIRE(as_vector(through.pairs()) == ref);
        REQUIRE(as_vector(brute.pairs()) == ref);
      }
      std::size_t missing = 0, contacts = 0;
      for (const SpherePair& p : reference_pairs(s, 0.0)) {  // every true contact is listed
        ++contacts;
        missing += !contains_pair(cells.pairs(), p) + !contains_pair(through.pairs(), p);
      }
      INFO("step " << step);
      REQUIRE(contacts > 0);
      REQUIRE(missing == 0);
    }
    // Rebuilds only when needed: far fewer than moves, but the skin was used up repeatedly.
    REQUIRE(rebuilds > 3);
    REQUIRE(rebuilds < moves / 3);
  }
}

TEST_CASE("body-pair list for the long-range cut-off matches brute force and keeps the guarantee",
          "[neighbor][bodies]") {
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  for (const double R : {1.0, 3.15e-7}) {
    const std::size_t n = 500;
    BodyArrays b;
    b.resize(n);
    const double L = 12.0 * R;
    for (std::size_t i = 0; i < n; ++i) {
      b.x[i] = L * u(rng);
      b.y[i] = L * u(rng);
      b.z[i] = 3.0 * L * u(rng);
    }
    const double cutoff = 3.0 * R, skin = 0.3 * R;
    LinkedCells cells{VerletSkin{.body_skin = skin}};
    BruteForceNeighbors brute{VerletSkin{.body_skin = skin}};
    auto reference = [&](double reach) {
      std::vector<BodyPair> out;
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = i + 1; j < n; ++j)
          if (std::sqrt((b.x[i] - b.x[j]) * (b.x[i] - b.x[j]) +
                        (b.y[i] - b.y[j]) * (b.y[i] - b.y[j]) +
                        (b.z[i] - b.z[j]) * (b.z[i] - b.z[j])) < reach)
            out.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)});
      return out;
    };
    REQUIRE(cells.bodies_need_rebuild(b));
    cells.rebuild_bodies(b, cutoff);
    brute.rebuild_bodies(b, cutoff);
    REQUIRE(as_vector(cells.body_pairs()) == reference(cutoff + skin));
    REQUIRE(as_vector(brute.body_pairs()) == reference(cutoff + skin));
    REQUIRE(std::fabs(cells.body_skin() - skin) <= 1e-12 * skin);
    int rebuilds = 0;
    for (int step = 0; step < 100; ++step) {
      for (std::size_t i = 0; i < n; ++i) {
        b.x[i] += 0.03 * R * g(rng);
        b.y[i] += 0.03 * R * g(rng);
        b.z[i] += 0.03 * R * g(rng);
      }
      if (cells.bodies_need_rebuild(b)) {
        ++rebuilds;
        cells.rebuild_bodies(b, cutoff);
        REQUIRE(as_vector(cells.body_pairs()) == reference(cutoff + skin));
      }
      std::size_t missing = 0;
      for (const BodyPair& p : reference(cutoff)) missing += !contains_pair(cells.body_pairs(), p);
      REQUIRE(missing == 0);
    }
    REQUIRE(rebuilds > 2);
  }
}

TEST_CASE("default skin is a fraction of the largest sphere radius", "[neighbor]") {
  std::mt19937_64 rng(3);
  SphereArrays s = random_spheres(rng, 50, 1e-7, 2.0, 2e-6, 0.0);
  const double rmax = *std::max_element(s.radius.begin(), s.radius.end());
  LinkedCells cells;
  cells.rebuild(s, 0.0);
  REQUIRE(std::fabs(cells.skin() - VerletSkin{}.skin_fraction * rmax) <= 1e-12 * rmax);
  REQUIRE(as_vector(cells.pairs()) == reference_pairs(s, VerletSkin{}.skin_fraction * rmax));
  REQUIRE_FALSE(cells.needs_rebuild(s));
  s.x[7] += 0.51 * cells.skin();
  REQUIRE(cells.needs_rebuild(s));
  s.resize(s.size() + 1);
  cells.rebuild(s, 0.0);
  REQUIRE_FALSE(cells.needs_rebuild(s));
  s.resize(s.size() - 1);
  REQUIRE(cells.needs_rebuild(s));  // sphere count changed
}

TEST_CASE("degenerate configurations", "[neighbor]") {
  LinkedCells cells{VerletSkin{.skin = 0.1}};
  SphereArrays s;
  cells.rebuild(s, 0.0);
  REQUIRE(cells.pairs().empty());
  s.resize(1);
  s.radius[0] = 1.0;
  cells.rebuild(s, 0.0);
  REQUIRE(cells.pairs().empty());
  // All at one point: zero-extent box.
  s.resize(4);
  for (std::uint32_t i = 0; i < 4; ++i) {
    s.x[i] = s.y[i] = s.z[i] = 5.0;
    s.radius[i] = 1.0;
    s.owner[i] = i / 2;
  }
  cells.rebuild(s, 0.0);
  REQUIRE(as_vector(cells.pairs()) == std::vector<SpherePair>{{0, 2}, {0, 3}, {1, 2}, {1, 3}});
  // Two touching spheres and one far away: the box is huge compared with the cells.
  s.resize(3);
  s.x = {0.0, 1.9, 1e9};
  s.y = {0.0, 0.0, 0.0};
  s.z = {0.0, 0.0, -1e9};
  s.radius = {1.0, 1.0, 1.0};
  s.owner = {0, 1, 2};
  cells.rebuild(s, 0.0);
  REQUIRE(as_vector(cells.pairs()) == std::vector<SpherePair>{{0, 1}});
  REQUIRE(cells.search() == SphereSearch::through_bodies);  // the measured default
  LinkedCells direct{VerletSkin{.skin = 0.1}, SphereSearch::direct};
  direct.rebuild(s, 0.0);
  REQUIRE(as_vector(direct.pairs()) == std::vector<SpherePair>{{0, 1}});
}

TEST_CASE("neighbour search rejects bad input with clear errors", "[neighbor][errors]") {
  using grains_test::contains;
  REQUIRE_THROWS_WITH(LinkedCells(VerletSkin{.skin = -1e-9}),
                      contains("skin must be finite and >= 0"));
  REQUIRE_THROWS_WITH(
      LinkedCells(VerletSkin{.body_skin = std::numeric_limits<double>::quiet_NaN()}),
      contains("body_skin"));
  REQUIRE_THROWS_WITH(BruteForceNeighbors(VerletSkin{.skin_fraction = 0.0}),
                      contains("skin_fraction"));
  REQUIRE_THROWS_WITH(LinkedCells(VerletSkin{}, SphereSearch::direct, 0),
                      contains("subdivision must be 1 to 4"));
  SphereArrays s;
  s.resize(3);
  s.x = {0.0, 1.0, 2.0};
  s.radius = {0.5, 0.5, 0.5};
  s.owner = {0, 1, 2};
  LinkedCells cells;
  BruteForceNeighbors brute;
  REQUIRE_THROWS_WITH(cells.rebuild(s, -1.0), contains("gap must be finite and >= 0"));
  s.y[1] = std::numeric_limits<double>::quiet_NaN();
  REQUIRE_THROWS_WITH(cells.rebuild(s, 0.0), contains("not finite"));
  REQUIRE_THROWS_WITH(brute.rebuild(s, 0.0), contains("not finite"));
  LinkedCells through{VerletSkin{}, SphereSearch::through_bodies};
  REQUIRE_THROWS_WITH(through.rebuild(s, 0.0), contains("not finite"));
  s.y[1] = 0.0;
  s.radius[2] = -0.1;
  REQUIRE_THROWS_WITH(cells.rebuild(s, 0.0), contains("radius is negative"));
  BodyArrays b;
  b.resize(2);
  REQUIRE_THROWS_WITH(cells.rebuild_bodies(b, 0.0), contains("cut-off must be finite and > 0"));
  REQUIRE_THROWS_WITH(brute.rebuild_bodies(b, -1.0), contains("cut-off"));
}

}  // namespace file_test_linked_cells
