// Each policy concept accepts what models it and rejects what does not.
#include "grains_test.hpp"
#include "test_policies.hpp"

#include <grains/boundary/gravity.hpp>
#include <grains/concepts.hpp>

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_concepts {

using namespace grains;
using namespace grains::test;

static_assert(ContactLaw<FakeContact>);
static_assert(!ContactLaw<int>);
static_assert(!ContactLaw<FakeLongRange>);
static_assert(LongRangePotential<FakeLongRange>);
static_assert(!LongRangePotential<int>);
static_assert(!LongRangePotential<FakeContact>);
static_assert(RotationIntegrator<FakeRotation>);
static_assert(!RotationIntegrator<int>);
static_assert(!RotationIntegrator<FakeNeighbors>);
static_assert(NeighborSearch<FakeNeighbors>);
static_assert(!NeighborSearch<int>);
static_assert(!NeighborSearch<FakeBoundary>);
static_assert(Boundary<FakeBoundary>);
static_assert(!Boundary<int>);
static_assert(!Boundary<Gravity>);
static_assert(Field<Gravity>);
static_assert(!Field<int>);
static_assert(!Field<FakeContact>);
static_assert(ParticleShape<Ball>);
static_assert(ParticleShape<Dumbbell>);
static_assert(!ParticleShape<int>);
static_assert(!ParticleShape<NotAPolicy>);

TEST_CASE("policy concepts are checked at compile time", "[core][concepts]") {
  // The static_asserts above are the test; this case makes the executable report them.
  REQUIRE(Field<Gravity>);
}

}  // namespace file_test_concepts
