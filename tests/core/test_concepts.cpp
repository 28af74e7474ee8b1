// Each policy concept accepts what models it and rejects what does not.
#include <grains/boundary/box_walls.hpp>
#include <grains/boundary/gravity.hpp>
#include <grains/boundary/wall_cohesion.hpp>
#include <grains/concepts.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/contact/materials.hpp>
#include <grains/contact/parts/coulomb_spring.hpp>
#include <grains/contact/parts/hooke.hpp>
#include <grains/io/checkpoint.hpp>
#include <grains/longrange/coarse_lennard_jones.hpp>
#include <grains/neighbor/brute_force.hpp>
#include <grains/neighbor/linked_cells.hpp>
#include <grains/particle/clump.hpp>
#include <grains/particle/sphere.hpp>
#include <grains/rotation/default.hpp>
#include <grains/rotation/explicit_euler.hpp>
#include <grains/rotation/fincham_leapfrog.hpp>
#include <grains/rotation/implicit_quaternion_leapfrog.hpp>
#include <grains/rotation/no_squish.hpp>

#include "grains_test.hpp"
#include "test_policies.hpp"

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

// The optional capabilities the simulation looks for, for the shipped policies (and one that
// lacks each, so that a concept accepting everything would fail).
static_assert(UniformField<Gravity>);
static_assert(!UniformField<WallCohesion>);
static_assert(RangedField<Gravity>);
static_assert(RangedField<WallCohesion>);
static_assert(!RangedField<FakeContact>);
static_assert(BoxBoundary<BoxWalls>);
static_assert(!BoxBoundary<PlaneWalls>);
static_assert(SlicedRotation<ImplicitQuaternionLeapfrog>);
static_assert(SlicedRotation<ExplicitEuler>);
static_assert(SlicedRotation<FinchamLeapfrog>);
static_assert(SlicedRotation<NoSquish>);
static_assert(SlicedRotation<DefaultRotation>);
static_assert(!SlicedRotation<int>);
static_assert(ImpulseAcceptingRotation<ImplicitQuaternionLeapfrog>);
static_assert(!ImpulseAcceptingRotation<ExplicitEuler>);
static_assert(!ImpulseAcceptingRotation<FinchamLeapfrog>);
static_assert(!ImpulseAcceptingRotation<NoSquish>);
static_assert(SkinnedNeighborSearch<LinkedCells>);
static_assert(SkinnedNeighborSearch<BruteForceNeighbors>);
static_assert(BodyNeighborSearch<LinkedCells>);
static_assert(BodyNeighborSearch<BruteForceNeighbors>);
static_assert(ShareCheckedNeighborSearch<LinkedCells>);
static_assert(ShareCheckedNeighborSearch<BruteForceNeighbors>);
static_assert(ThreadedNeighborSearch<LinkedCells>);
static_assert(!ThreadedNeighborSearch<BruteForceNeighbors>);
static_assert(!SkinnedNeighborSearch<FakeNeighbors>);
static_assert(!BodyNeighborSearch<FakeNeighbors>);
static_assert(!ShareCheckedNeighborSearch<FakeNeighbors>);
static_assert(ImpactCheckedLaw<HertzMindlin>);
static_assert(ImpactCheckedLaw<Materials<HertzMindlin>>);
static_assert(!ImpactCheckedLaw<FakeContact>);
static_assert(StiffDampingLaw<HertzMindlin>);
static_assert(StiffDampingLaw<Materials<HertzMindlin>>);
static_assert(!StiffDampingLaw<FakeContact>);
static_assert(MultiMaterialLaw<Materials<HertzMindlin>>);
static_assert(!MultiMaterialLaw<HertzMindlin>);
static_assert(ShapeWithVolume<Sphere>);
static_assert(ShapeWithVolume<Clump<3>>);
static_assert(Checkpointable<Gravity, checkpoint::Saver>);
static_assert(Checkpointable<Gravity, checkpoint::Loader>);
static_assert(Checkpointable<HertzMindlin, checkpoint::Saver>);
static_assert(Checkpointable<BoxWalls, checkpoint::Loader>);
static_assert(Checkpointable<LinkedCells, checkpoint::Saver>);
static_assert(Checkpointable<CoarseLennardJones, checkpoint::Loader>);
static_assert(Checkpointable<ImplicitQuaternionLeapfrog, checkpoint::Saver>);
static_assert(Checkpointable<WallCohesion, checkpoint::Saver>);
static_assert(!Checkpointable<int, checkpoint::Saver>);
static_assert(Validated<Gravity>);
static_assert(Validated<BoxWalls>);
static_assert(Validated<LinkedCells>);
static_assert(!Validated<int>);
// The contact parts (concepts/contact_part.hpp): every shipped part, with each other kind.
static_assert(NormalPart<contact::Hertz>);
static_assert(NormalPart<contact::Hooke>);
static_assert(!NormalPart<contact::Viscous>);
static_assert(!NormalPart<int>);
static_assert(DampingPart<contact::Viscous, contact::Hertz>);
static_assert(DampingPart<contact::Restitution, contact::Hooke>);
static_assert(DampingPart<contact::Undamped, contact::Hertz>);
static_assert(!DampingPart<contact::Hooke, contact::Hertz>);
static_assert(TangentialPart<contact::MindlinDeresiewicz, contact::Hertz, contact::Restitution>);
static_assert(TangentialPart<contact::CoulombSpring, contact::Hooke, contact::Viscous>);
static_assert(TangentialPart<contact::Frictionless, contact::Hooke, contact::Undamped>);
static_assert(!TangentialPart<contact::Viscous, contact::Hertz, contact::Viscous>);

TEST_CASE("policy concepts are checked at compile time", "[core][concepts]") {
  // The static_asserts above are the test; this case makes the executable report them.
  REQUIRE(Field<Gravity>);
  STATIC_REQUIRE(UniformField<Gravity>);
  STATIC_REQUIRE(ImpulseAcceptingRotation<ImplicitQuaternionLeapfrog>);
  STATIC_REQUIRE(StiffDampingLaw<HertzMindlin>);
}

}  // namespace file_test_concepts
