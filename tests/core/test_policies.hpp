#pragma once
// Minimal policies that model each concept, for the core tests of composition and storage.
#include <array>
#include <grains/concepts.hpp>
#include <grains/passes/contact_passes.hpp>   // the passes that run the fake laws
#include <grains/passes/long_range_pass.hpp>  // and the fake potential
#include <grains/rotation/default.hpp>        // and turn the anisotropic particle
#include <span>
#include <vector>

namespace grains::test {

struct Ball {
  static constexpr std::size_t sphere_count = 1;
  static constexpr bool isotropic = true;
  double m = 2.0;  ///< [kg]
  double r = 0.5;  ///< [m]
  double mass() const { return m; }
  Eigen::Vector3d principal_moments() const { return Eigen::Vector3d::Constant(0.4 * m * r * r); }
  std::array<PrimarySphere, 1> body_spheres() const { return {PrimarySphere{{0, 0, 0}, r}}; }
  double bounding_radius() const { return r; }
};

/// Two spheres on the body x axis, unequal moments (needs a rotation integrator).
struct Dumbbell {
  static constexpr std::size_t sphere_count = 2;
  static constexpr bool isotropic = false;
  double mass() const { return 1.0; }
  Eigen::Vector3d principal_moments() const { return {0.1, 0.6, 0.6}; }
  std::array<PrimarySphere, 2> body_spheres() const {
    return {PrimarySphere{{-1, 0, 0}, 0.5}, PrimarySphere{{1, 0, 0}, 0.5}};
  }
  double bounding_radius() const { return 1.5; }
};

struct FakeContact {
  struct History {
    double s = 0;
  };
  ContactForce force(const ContactPoint&, History&, double) const { return {}; }
  TimeStepLimit time_step_limit(const ContactScale&) const { return {}; }
  void validate() const {}
};
struct OtherFakeContact : FakeContact {};

struct FakeLongRange {
  double cutoff() const { return 1.0; }
  LongRangePair pair(double, double) const { return {}; }
  TimeStepLimit time_step_limit(double, double) const { return {}; }
  void validate() const {}
};

/// Torque-free exact rotation with constant omega_world: only valid for the tests' torque-free use.
struct FakeRotation {
  static constexpr const char* name = "fake";
  int initialized = 0;
  void initialize(const RotationBatch&, double) { ++initialized; }
  void pre_force(const RotationBatch&, double) {}
  RotationReport post_force(const RotationBatch&, double) { return {}; }
  TimeStepLimit time_step_limit(const RotationBatch&) const {
    return {"fake rotation", 1.0, "test"};
  }
};

struct FakeNeighbors {
  std::vector<SpherePair> list;
  void rebuild(const SphereArrays&, double) {}
  bool needs_rebuild(const SphereArrays&) const { return false; }
  std::span<const SpherePair> pairs() const { return list; }
};

struct FakeBoundary {
  std::array<Plane, 1> p{Plane{{0, 0, 1}, 0.0}};
  std::span<const Plane> planes() const { return p; }
};

struct NotAPolicy {
  int x = 0;
};

}  // namespace grains::test
