// Simulation finds each policy by the concept it models, in any order; absent ones cost nothing.
#include <grains/boundary/gravity.hpp>
#include <grains/simulation.hpp>
#include <type_traits>

#include "grains_test.hpp"
#include "test_policies.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_composition {

using namespace grains;
using namespace grains::test;

using SimA = Simulation<Dumbbell, FakeContact, FakeRotation, FakeNeighbors, Gravity>;
using SimB = Simulation<Dumbbell, Gravity, FakeNeighbors, FakeRotation, FakeContact>;
static_assert(SimA::has_contact_law && SimB::has_contact_law);
static_assert(SimA::has_rotation_integrator && SimB::has_rotation_integrator);
static_assert(SimA::has_neighbor_search && !SimA::has_long_range && !SimA::has_boundary);
static_assert(SimA::field_count == 1);

using Bare = Simulation<Ball>;
using WithGravity = Simulation<Ball, Gravity>;
static_assert(!Bare::has_contact_law && !Bare::has_rotation_integrator && Bare::field_count == 0);

TEST_CASE("policies are found in any order and reached by type", "[core][composition]") {
  SimA a{FakeContact{}, FakeRotation{}, FakeNeighbors{}, Gravity{{0, 0, -1}}};
  SimB b{Gravity{{0, 0, -2}}, FakeNeighbors{}, FakeRotation{}, FakeContact{}};
  REQUIRE(a.policy<Gravity>().acceleration.z() == -1.0);
  REQUIRE(b.policy<Gravity>().acceleration.z() == -2.0);
  a.add_particle(Dumbbell{}, {0, 0, 0});
  a.set_time_step(1e-3);
  a.step();
  REQUIRE(a.policy<FakeRotation>().initialized == 1);
}

TEST_CASE("the constructor takes some of the policies in any order, the rest defaulted",
          "[core][composition]") {
  FakeRotation turned;
  turned.initialized = 7;  // a value the default does not have
  SimA a{Gravity{{0, 0, -3}}, turned};
  REQUIRE(a.policy<Gravity>().acceleration.z() == -3.0);
  REQUIRE(a.policy<FakeRotation>().initialized == 7);
  REQUIRE(a.policy<FakeNeighbors>().list.empty());
  static_assert(!std::is_constructible_v<SimA, Gravity, Gravity>, "a policy given twice");
  static_assert(!std::is_constructible_v<SimA, double>, "not a policy of the pack");
}

TEST_CASE("storage is structure of arrays, spheres contiguous per body", "[core][storage]") {
  SimA sim{FakeContact{}, FakeRotation{}, FakeNeighbors{}, Gravity{}};
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.5 * M_PI, Eigen::Vector3d::UnitZ()));
  sim.add_particle(Dumbbell{}, {1, 2, 3});
  sim.add_particle(Dumbbell{}, {-1, 0, 0}, q, {0.5, 0, 0});
  const auto& s = sim.spheres();
  REQUIRE(s.size() == 4);
  REQUIRE(s.owner[0] == 0);
  REQUIRE(s.owner[1] == 0);
  REQUIRE(s.owner[2] == 1);
  REQUIRE(s.owner[3] == 1);
  // Body 1 turned by 90 degrees about z: its body x axis points along world y.
  REQUIRE((s.position(2) - Eigen::Vector3d(-1, -1, 0)).norm() < 1e-15);
  REQUIRE((s.position(3) - Eigen::Vector3d(-1, 1, 0)).norm() < 1e-15);
  REQUIRE(sim.bodies().vx[1] == 0.5);
  REQUIRE(sim.bodies().mass[1] == 1.0);
  REQUIRE(sim.bodies().x.size() == 2);
  // Unit-stride arrays, each aligned to a cache line.
  REQUIRE(reinterpret_cast<std::uintptr_t>(sim.bodies().x.data()) % 64 == 0);
  REQUIRE(reinterpret_cast<std::uintptr_t>(s.radius.data()) % 64 == 0);
}

TEST_CASE("bad set-up is refused before any step", "[core][validation]") {
  WithGravity sim{Gravity{}};
  REQUIRE_THROWS_WITH(sim.set_time_step(-1.0), grains_test::contains("dt must be positive"));
  REQUIRE_THROWS_WITH(sim.add_particle(Ball{}, {std::nan(""), 0, 0}),
                      grains_test::contains("position"));
  REQUIRE_THROWS_WITH(sim.add_particle(Ball{}, {0, 0, 0}, Eigen::Quaterniond(0, 0, 0, 0)),
                      grains_test::contains("orientation"));
  REQUIRE_THROWS_WITH(sim.add_particle(Ball{-1.0, 0.5}, {0, 0, 0}), grains_test::contains("mass"));
  REQUIRE_THROWS_WITH(sim.initialize(), grains_test::contains("set_time_step"));
  REQUIRE_THROWS_WITH(WithGravity(Gravity{{0, std::nan(""), 0}}), grains_test::contains("finite"));
}

}  // namespace file_test_composition
