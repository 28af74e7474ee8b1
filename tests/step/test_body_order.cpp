// Bodies are stored along a space-filling curve; the API must not show it: every index handed
// out or taken is the add_particle() index, and the physics is the same as in the order added.
#include <algorithm>
#include <grains/boundary/box_walls.hpp>
#include <grains/boundary/gravity.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/longrange/coarse_lennard_jones.hpp>
#include <grains/neighbor/linked_cells.hpp>
#include <grains/simulation.hpp>
#include <grains/state/body_order.hpp>
#include <map>
#include <random>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "grains_test.hpp"
#include "step/pile.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_body_order {

using namespace grains;
using test::PaperTriplet;

namespace {
const HertzMindlin law = test::pile_law();
using Pile = Simulation<PaperTriplet, HertzMindlin, LinkedCells, BoxWalls, Gravity>;
Pile pile(int count) {
  return Pile{law, LinkedCells{}, BoxWalls{.lower = {0, 0, 0}, .upper = test::pile_box(count)},
              Gravity{{0, 0, -2e5}}};
}
}  // namespace

TEST_CASE("Morton keys interleave the bits of the three cell indices", "[order]") {
  REQUIRE(detail::morton_key(1, 0, 0) == 1);
  REQUIRE(detail::morton_key(0, 1, 0) == 2);
  REQUIRE(detail::morton_key(0, 0, 1) == 4);
  REQUIRE(detail::morton_key(2, 0, 0) == 8);
  REQUIRE(detail::morton_key(3, 5, 6) ==
          0b110'101'011);              // x = 011, y = 101, z = 110: (z y x) per bit
  const std::uint64_t top = 0x1fffff;  // all 21 bits of each: all 63 bits of the key
  REQUIRE(detail::morton_key(top, top, top) == 0x7fffffffffffffffULL);
  REQUIRE(detail::morton_key(top, 0, 0) == 0x1249249249249249ULL);
}

TEST_CASE("the keys' radix sort is std::stable_sort's permutation", "[order]") {
  // Keys over all 64 bits drawn from 40 values (many equal keys), one byte the same in all.
  std::mt19937_64 rng(7);
  std::vector<std::uint64_t> pool(40);
  for (std::uint64_t& k : pool) k = (rng() & ~0xff0000ULL) | 0x5a0000ULL;
  for (const std::size_t n : {0u, 1u, 2u, 17u, 1000u}) {
    std::vector<std::uint64_t> key(n);
    for (std::uint64_t& k : key) k = pool[rng() % pool.size()];
    std::vector<std::uint32_t> order(n), expected(n);
    for (std::uint32_t i = 0; i < n; ++i) order[i] = expected[i] = (i * 7919u) % n;
    std::stable_sort(expected.begin(), expected.end(),
                     [&](std::uint32_t u, std::uint32_t v) { return key[u] < key[v]; });
    detail::stable_sort_by_key(order, key);
    REQUIRE(order == expected);
  }
}

TEST_CASE("the space-filling order is a permutation that keeps close bodies close", "[order]") {
  // Bodies of an 8 x 8 x 8 lattice in a random order: sorted, each run of 8 fills one 2 x 2 x 2
  // cube of the lattice, as the Morton curve does.
  BodyArrays b;
  const auto order = test::shuffled_cells(512);
  b.resize(512);
  for (std::size_t k = 0; k < 512; ++k) {
    const int i = order[k];
    b.x[k] = 1e-6 * (i % 8);
    b.y[k] = 1e-6 * ((i / 8) % 8);
    b.z[k] = 1e-6 * (i / 64);
  }
  const std::vector<std::uint32_t> sorted = space_filling_order(b);
  std::vector<std::uint32_t> seen(sorted);
  std::sort(seen.begin(), seen.end());
  for (std::uint32_t k = 0; k < 512; ++k) REQUIRE(seen[k] == k);
  for (std::size_t run = 0; run < 64; ++run) {
    double lo[3] = {1, 1, 1}, hi[3] = {-1, -1, -1};
    for (std::size_t m = 0; m < 8; ++m) {
      const std::uint32_t s = sorted[run * 8 + m];
      const double c[3] = {b.x[s], b.y[s], b.z[s]};
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], c[a]);
        hi[a] = std::max(hi[a], c[a]);
      }
    }
    for (int a = 0; a < 3; ++a) REQUIRE(std::abs(hi[a] - lo[a] - 1e-6) <= 1e-18);
  }
}

namespace {
using Key = std::tuple<std::uint32_t, std::uint32_t, std::uint32_t, std::uint32_t>;
/// The contacts by (body i, body j, sphere i, sphere j), with the force on body i (a pair that
/// comes the other way round is turned).
std::map<Key, Eigen::Vector3d> contacts_of(const Pile& s) {
  std::map<Key, Eigen::Vector3d> m;
  s.for_each_contact([&](const ContactView& c) {
    if (!c.wall() && c.body_i > c.body_j)
      m[{c.body_j, c.body_i, c.sphere_j, c.sphere_i}] = -c.force;
    else
      m[{c.body_i, c.body_j, c.sphere_i, c.sphere_j}] = c.force;
  });
  return m;
}

/// The same scene twice from `place(sim, n, order)` with the bodies added in a random order: the
/// first stored as added, the second along the curve (the default).
template <class Place>
std::pair<Pile, Pile> as_added_and_sorted(int n, Place place) {
  const auto order = test::shuffled_cells(n);
  std::pair<Pile, Pile> s{pile(n), pile(n)};
  s.first.set_body_order(BodyOrder::as_added);
  place(s.first, n, order);
  place(s.second, n, order);
  return s;
}
}  // namespace

TEST_CASE("the API numbers bodies as add_particle did, whatever the storage order",
          "[order][step]") {
  // 36 triplets overlapping on a 0.45 um lattice, added in a random order, stored as added and
  // along the curve: at t0 the same contacts and forces, seen through the same indices.
  const int n = 36;
  auto [a, b] = as_added_and_sorted(
      n, [](Pile& s, int count, const auto& order) { test::place_jammed(s, count, order); });
  a.initialize();
  b.initialize();
  REQUIRE_THROWS_WITH(b.set_body_order(BodyOrder::as_added), grains_test::contains("before"));
  REQUIRE(a.contact_count() == b.contact_count());
  REQUIRE(a.contact_count() >= 20);
  double largest = 0.0, largest_torque = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    largest = std::max(largest, a.bodies().force(i).norm());
    largest_torque = std::max(largest_torque, a.bodies().torque(i).norm());
  }
  for (std::size_t i = 0; i < n; ++i) {
    REQUIRE(a.bodies().position(i) == b.bodies().position(i));
    REQUIRE(a.bodies().velocity(i) == b.bodies().velocity(i));
    REQUIRE((a.bodies().force(i) - b.bodies().force(i)).norm() <= 1e-12 * largest);
    REQUIRE((a.bodies().torque(i) - b.bodies().torque(i)).norm() <= 1e-12 * largest_torque);
    for (std::size_t k = 0; k < 3; ++k) {
      REQUIRE(a.spheres().position(3 * i + k) == b.spheres().position(3 * i + k));
      REQUIRE(b.spheres().owner[3 * i + k] == i);
    }
  }
  const auto ca = contacts_of(a), cb = contacts_of(b);
  REQUIRE(ca.size() == a.contact_count() + a.wall_contact_count());
  REQUIRE(ca.size() == cb.size());
  for (const auto& [key, f] : ca) {
    REQUIRE(cb.count(key) == 1);
    REQUIRE((cb.at(key) - f).norm() <= 1e-12 * f.norm());
    REQUIRE(std::get<2>(key) / 3 == std::get<0>(key));  // sphere i belongs to body i
    if (std::get<1>(key) != ContactView::no_body) REQUIRE(std::get<3>(key) / 3 == std::get<1>(key));
  }
}

TEST_CASE("a pile stored along the curve follows the pile stored as added", "[order][step]") {
  // The pile scene added in a random order: the same physics up to rounding (forces summed in
  // another order), which the pile amplifies about a hundredfold per 5000 steps here (measured:
  // 2e-17 m after 5000 steps, 6e-13 m after 15 000); after 15 000 steps it must still be rounding,
  // far below the overlaps (~1e-10 m) that a wrong force would reach within steps.
  const int n = 36;
  auto [a, b] = as_added_and_sorted(
      n, [](Pile& s, int count, const auto& order) { test::place_pile(s, count, order); });
  std::size_t contacts = 0;
  for (int chunk = 0; chunk < 3; ++chunk) {
    a.run(5000);
    b.run(5000);
    REQUIRE(a.contact_count() == b.contact_count());
    REQUIRE(a.wall_contact_count() == b.wall_contact_count());
    contacts += a.contact_count() + a.wall_contact_count();
  }
  REQUIRE(contacts >= 5);
  double dx = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    dx = std::max(dx, (a.bodies().position(i) - b.bodies().position(i)).norm());
  INFO("largest position difference " << dx << " m");
  REQUIRE(dx <= 1e-11);
  REQUIRE(std::abs(a.energy().total() - b.energy().total()) <= 1e-9 * std::abs(a.energy().total()));
}

TEST_CASE("errors before the run name the bodies as the user numbered them", "[order][step]") {
  // Particles 0 and 7 of a shuffled lattice overlap: the message names them, not their storage
  // places.
  Pile s = pile(18);
  auto order = test::shuffled_cells(18);
  test::place_pile(s, 18, order);
  Pile t = pile(19);
  test::place_pile(t, 18, order);
  // A copy of particle 7 moved by a tenth of its small sphere's radius overlaps it.
  t.add_particle(PaperTriplet{}, t.bodies().position(7) + Eigen::Vector3d(1e-8, 0, 0),
                 t.bodies().orientation(7));
  REQUIRE_NOTHROW(s.initialize());
  try {
    t.initialize();
    FAIL("the overlap was not refused");
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    INFO(m);
    REQUIRE((m.find("particles 7 and 18 ") != std::string::npos ||
             m.find("particles 18 and 7 ") != std::string::npos));
  }
}

TEST_CASE("long_range_force takes the add_particle index", "[order][longrange]") {
  using Cohesive =
      Simulation<PaperTriplet, HertzMindlin, CoarseLennardJones, LinkedCells, BoxWalls, Gravity>;
  const int n = 27;
  const auto order = test::shuffled_cells(n);
  const CoarseLennardJones lj{.epsilon = 1e-20, .effective_radius = 3.15e-7};
  auto make = [&](BodyOrder o) {
    Cohesive s{law, lj, LinkedCells{}, BoxWalls{.lower = {0, 0, 0}, .upper = test::pile_box(n)},
               Gravity{{0, 0, -9.81}}};
    s.set_body_order(o);
    test::place_pile(s, n, order);
    s.initialize();
    return s;
  };
  const Cohesive a = make(BodyOrder::as_added), b = make(BodyOrder::space_filling);
  double largest = 0.0;
  for (std::size_t i = 0; i < n; ++i) largest = std::max(largest, a.long_range_force(i).norm());
  REQUIRE(largest > 0.0);  // neighbours within the cut-off
  for (std::size_t i = 0; i < n; ++i)
    REQUIRE((a.long_range_force(i) - b.long_range_force(i)).norm() <= 1e-12 * largest);
  REQUIRE_THROWS_AS(a.long_range_force(n), std::out_of_range);
}

}  // namespace file_test_body_order
