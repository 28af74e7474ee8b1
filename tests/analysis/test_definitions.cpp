// The paper's definitions as options, on hand-built packings whose answers are counted by hand:
// whole-bodies φ (bodies by centre of mass, a centre on a face counting 1/2), z by offset or ratio,
// wall partners in or out, partners anywhere or in the region, and the lateral wall gaps.
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <grains/analysis/coordination.hpp>
#include <grains/analysis/lateral_gap.hpp>
#include <grains/analysis/packing_fraction.hpp>
#include <grains/particle/mass_properties.hpp>
#include <grains/shapes/sigma2v_triplet.hpp>
#include <limits>
#include <numbers>
#include <vector>

#include "grains_test.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_definitions {

using Eigen::Vector3d;
using grains::analysis::AxisBox;

namespace {

constexpr double pi = std::numbers::pi;
constexpr double um = 1e-6;

double ball(double r) { return 4.0 / 3.0 * pi * r * r * r; }

/// The scene's closed form of the triplet's union volume [m^3].
double triplet_volume() {
  namespace t = grains::shapes::paper_triplet;
  const double a = t::a, b = t::b, d = t::d;
  return 4.0 * pi / 3.0 * (2 * a * a * a + b * b * b) -
         pi * (a + b - d) * (a + b - d) *
             (d * d + 2 * a * d - 3 * a * a + 2 * b * d + 6 * a * b - 3 * b * b) / (6 * d);
}

/// Bodies built one by one: spheres (centre offsets from the body's centre of mass) placed at a
/// centre of mass, rotated by q.
struct Bed {
  grains::SphereArrays s;
  grains::BodyArrays b;
  void add(const Vector3d& com, const std::vector<grains::PrimarySphere>& frame,
           const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
    const std::size_t body = b.size(), first = s.size();
    b.resize(body + 1);
    b.set_position(body, com);
    s.resize(first + frame.size());
    for (std::size_t k = 0; k < frame.size(); ++k) {
      const Vector3d p = com + q * frame[k].center;
      s.x[first + k] = p.x();
      s.y[first + k] = p.y();
      s.z[first + k] = p.z();
      s.radius[first + k] = frame[k].radius;
      s.owner[first + k] = static_cast<std::uint32_t>(body);
    }
  }
  void sphere(const Vector3d& c, double r) { add(c, {{Vector3d::Zero(), r}}); }
};

/// The paper's triplet about its centre of mass.
std::vector<grains::PrimarySphere> triplet_frame() {
  const auto shape = grains::shapes::paper_triplet::spheres();
  const auto mp = grains::mass_properties(shape, grains::shapes::paper_triplet::density);
  std::vector<grains::PrimarySphere> f;
  for (const auto& sp : shape) f.push_back({sp.center - mp.center_of_mass, sp.radius});
  return f;
}

}  // namespace

TEST_CASE("body_volume is the union volume: the scene's closed form and mass / density",
          "[analysis][packing]") {
  Bed bed;
  bed.add(Vector3d(1, 2, 3) * um, triplet_frame(),
          Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Vector3d(1, 2, 3).normalized())));
  const auto ranges = grains::analysis::body_sphere_ranges(bed.s.owner, 1, "test");
  const double v = grains::analysis::body_volume(bed.s, ranges[0]);
  CHECK(std::abs(v / triplet_volume() - 1.0) <= 1e-13);
  CHECK(std::abs(v / 39.85e-21 - 1.0) <= 1e-3);
  const auto shape = grains::shapes::paper_triplet::spheres();
  const double rho = grains::shapes::paper_triplet::density;
  CHECK(std::abs(v / (grains::mass_properties(shape, rho).mass / rho) - 1.0) <= 1e-13);
}

TEST_CASE("whole-bodies phi counts the bodies by centre of mass, each with its own volume",
          "[analysis][packing]") {
  // Container [0, 4 µm]^3, virtual box [0.3, 3.7]^2 x [0.3, 3] µm (top given).
  const AxisBox container{Vector3d::Zero(), Vector3d::Constant(4 * um)};
  const auto tri = triplet_frame();
  const Eigen::Quaterniond q(Eigen::AngleAxisd(1.1, Vector3d(0.3, -1, 0.5).normalized()));
  Bed bed;
  bed.add(Vector3d(1, 1, 1) * um, tri, q);          // inside: 1
  bed.add(Vector3d(2, 2, 2) * um, tri);             // inside: 1
  bed.add(Vector3d(0.2, 2, 2) * um, tri, q);        // centre outside (spheres partly inside): 0
  bed.add(Vector3d(3.65, 2, 1) * um, tri, q);       // centre inside, spheres out through x = 3.7: 1
  bed.add(Vector3d(2, 2, 3) * um, tri, q);          // centre on the top face: 1/2
  bed.add(Vector3d(0.3, 0.3, 1.5) * um, tri, q);    // centre on the edge x = y = 0.3 µm: 1/4
  bed.add(Vector3d(2, 2, 3.5) * um, tri);           // above the top: 0
  bed.sphere(Vector3d(2.5, 1, 1) * um, 0.15 * um);  // another kind of body, inside: its own volume
  const auto res = grains::analysis::packing_fraction(
      bed.s, bed.b, container, {.wall_inset = 0.3 * um, .top_height = 3 * um});
  CHECK(res.region.lo.x() == 0.3 * um);
  CHECK(res.region.hi.z() == 3 * um);
  CHECK(res.whole_bodies == 4.75);
  const double v_box = (3.4 * um) * (3.4 * um) * (2.7 * um);
  const double expected = (3.75 * triplet_volume() + ball(0.15 * um)) / v_box;
  CHECK(std::abs(res.whole_body_volume / (expected * v_box) - 1.0) <= 1e-12);
  CHECK(std::abs(res.phi_whole_bodies / expected - 1.0) <= 1e-12);
  // The exact φ of the same call differs (cut and outside bodies count by their solid inside).
  CHECK(std::abs(res.phi - res.phi_whole_bodies) > 1e-3 * expected);
  // A centre off the face by 1e-12 of the box edge or less still counts as on it (rounding);
  // one 1e-9 of the edge inside counts whole.
  const grains::analysis::PackingFractionOptions opt{.wall_inset = 0.3 * um, .top_height = 3 * um};
  Bed near = bed;
  near.b.z[4] = 3 * um - 0.5e-12 * 2.7 * um;
  CHECK(grains::analysis::packing_fraction(near.s, near.b, container, opt).whole_bodies == 4.75);
  near.b.z[4] = 3 * um - 1e-9 * 2.7 * um;
  CHECK(grains::analysis::packing_fraction(near.s, near.b, container, opt).whole_bodies == 5.25);
  auto bad = opt;
  bad.face_tolerance = -1.0;
  CHECK_THROWS_WITH(grains::analysis::packing_fraction(bed.s, bed.b, container, bad),
                    grains_test::contains("face_tolerance"));
}

TEST_CASE("whole-bodies phi of a lattice: the top layer on the box top counts half",
          "[analysis][packing]") {
  // The paper's start on 3 x 3 x 4 cells of 0.8 µm: one triplet per cell centre, random
  // orientations. Virtual box [0.3, 2.1]^2 x [0.3, 2.8] µm, its top the top layer's (equal) height:
  // 27 centres inside, the 9 of the top layer on the top face: 31.5 bodies.
  const double a0 = 0.8 * um;
  const AxisBox container{Vector3d::Zero(), Vector3d(3 * a0, 3 * a0, 4 * a0)};
  const auto tri = triplet_frame();
  Bed bed;
  int n = 0;
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i, ++n)
        bed.add(Vector3d((i + 0.5) * a0, (j + 0.5) * a0, (k + 0.5) * a0), tri,
                Eigen::Quaterniond(Eigen::AngleAxisd(
                    0.37 * n, Vector3d(std::sin(n), std::cos(2.0 * n), 0.4).normalized())));
  const auto res = grains::analysis::packing_fraction(bed.s, bed.b, container);
  // The mean of equal heights, rounded (within a few ulps): the top layer on the face within its
  // tolerance.
  CHECK(std::abs(res.top_layer_height - 3.5 * a0) <= 1e-15 * 3.5 * a0);
  CHECK(res.top_layer_columns == 9);
  CHECK(res.whole_bodies == 31.5);
  const double v_box = (3 * a0 - 0.6 * um) * (3 * a0 - 0.6 * um) * (3.5 * a0 - 0.3 * um);
  CHECK(std::abs(res.phi_whole_bodies / (31.5 * triplet_volume() / v_box) - 1.0) <= 1e-12);
}

/// The star of the z tests: a centre sphere (r = 0.1 µm, body 0) and `partners` single-sphere
/// bodies at centre distances 0.22 (+x), 0.24 (-x), 0.34 (+y) and 0.36 µm (-y), in that order.
const Vector3d star_centre(2 * um, 2 * um, 2 * um);
Bed star(int partners) {
  const double r = 0.1 * um;
  const Vector3d offsets[4] = {{0.22, 0, 0}, {-0.24, 0, 0}, {0, 0.34, 0}, {0, -0.36, 0}};
  Bed bed;
  bed.sphere(star_centre, r);
  for (int k = 0; k < partners; ++k) bed.sphere(star_centre + offsets[k] * um, r);
  return bed;
}

TEST_CASE("z by offset or ratio: pairs on either side of each threshold",
          "[analysis][coordination]") {
  // A centre body C and four single-sphere partners (r = 0.1 µm) at centre distances 0.22, 0.24,
  // 0.34 and 0.36 µm, far enough from one another (>= 0.405 µm) never to touch. Thresholds:
  // offset 0.15 µm: 0.35; offset 0.05: 0.25; ratio 1.15: 0.23; ratio 1.75: 0.35.
  const Vector3d c = star_centre;
  const Bed bed = star(4);
  const AxisBox only_c{c - Vector3d::Constant(0.05 * um), c + Vector3d::Constant(0.05 * um)};
  const auto z = [&](const grains::analysis::CoordinationOptions& o) {
    const auto res = grains::analysis::mean_coordination(bed.s, bed.b, only_c, o);
    REQUIRE(res.bodies == 1);
    return res.mean;
  };
  CHECK(z({}) == 3.0);
  CHECK(z({.contact_offset = 0.15 * um}) == 3.0);
  CHECK(z({.contact_offset = 0.05 * um}) == 2.0);
  CHECK(z({.contact_ratio = 1.15}) == 1.0);
  CHECK(z({.contact_offset = 0.05 * um, .contact_ratio = 1.75}) ==
        3.0);  // the ratio replaces the offset
  CHECK(z({.contact_offset = 0.0}) == 0.0);
  // Every body: C's partners, and each touching partner has C.
  const auto all =
      grains::analysis::coordination_numbers(bed.s, bed.b.size(), {.contact_ratio = 1.15});
  CHECK(all == std::vector<std::uint32_t>{1, 1, 0, 0, 0});
  CHECK(grains::analysis::sphere_contacts(bed.s, {.contact_offset = 0.05 * um}) == 2);
  CHECK(grains::analysis::sphere_contacts(bed.s, {.contact_ratio = 1.15}) == 1);
  CHECK_THROWS_WITH(z({.contact_ratio = 0.0}), grains_test::contains("contact_ratio = 0"));
  CHECK_THROWS_WITH(z({.contact_ratio = std::numeric_limits<double>::quiet_NaN()}),
                    grains_test::contains("contact_ratio"));
}

TEST_CASE("z with partners only in the region", "[analysis][coordination]") {
  // The same star, the region holding C and its +x partner only: with partners anywhere C has 3
  // and the partner 1 (z = 2); in the region C keeps only that partner (z = 1).
  const Vector3d c = star_centre;
  const Bed bed = star(3);
  const AxisBox region{c - Vector3d::Constant(0.05 * um), c + Vector3d(0.25, 0.05, 0.05) * um};
  const auto anywhere = grains::analysis::mean_coordination(bed.s, bed.b, region);
  CHECK(anywhere.bodies == 2);
  CHECK(anywhere.partner_sum == 4);
  const auto in_region =
      grains::analysis::mean_coordination(bed.s, bed.b, region, {.partners_in_region = true});
  CHECK(in_region.bodies == 2);
  CHECK(in_region.partner_sum == 2);
  CHECK(in_region.mean == 1.0);
  CHECK_THROWS_WITH(
      grains::analysis::coordination_numbers(bed.s, bed.b.size(), {.partners_in_region = true}),
      grains_test::contains("use mean_coordination"));
}

TEST_CASE("z with wall partners: each wall face a body reaches counts once",
          "[analysis][coordination]") {
  // Container [0, 4 µm]^3, spheres of r = 0.1 µm; reach to a wall: centre-to-plane distance
  // < r + offset (0.25 µm at 0.15 µm) or < ratio r.
  const double r = 0.1 * um;
  const AxisBox container{Vector3d::Zero(), Vector3d::Constant(4 * um)};
  Bed bed;
  bed.sphere(Vector3d(0.2, 2, 2) * um, r);  // 0: x lo at 0.2 µm: reached at offset 0.15, not 0.05
  bed.sphere(Vector3d(0.2, 0.2, 0.2) * um, r);  // 1: a corner: x lo, y lo and the floor
  bed.sphere(Vector3d(3.82, 2, 3) * um, r);  // 2: x hi at 0.18 µm: reached at offset 0.15, not 0.05
  bed.sphere(Vector3d(2, 2, 2) * um, r);     // 3: no wall
  // 4: a two-sphere body whose both spheres reach the top wall: once.
  bed.add(Vector3d(1, 3, 3.8) * um,
          {{Vector3d(-0.1, 0, 0) * um, r}, {Vector3d(0.1, 0, 0) * um, r}});
  const auto with =
      grains::analysis::coordination_numbers(bed.s, bed.b.size(), {.walls = container});
  CHECK(with == std::vector<std::uint32_t>{1, 3, 1, 0, 1});
  CHECK(grains::analysis::coordination_numbers(bed.s, bed.b.size()) ==
        std::vector<std::uint32_t>{0, 0, 0, 0, 0});
  CHECK(grains::analysis::coordination_numbers(bed.s, bed.b.size(),
                                               {.contact_offset = 0.05 * um, .walls = container}) ==
        std::vector<std::uint32_t>{0, 0, 0, 0, 0});
  // Ratio 2.5: reach 0.25 µm, as offset 0.15.
  CHECK(grains::analysis::coordination_numbers(bed.s, bed.b.size(),
                                               {.contact_ratio = 2.5, .walls = container}) ==
        std::vector<std::uint32_t>{1, 3, 1, 0, 1});
  const auto res =
      grains::analysis::mean_coordination(bed.s, bed.b, container, {.walls = container});
  CHECK(res.bodies == 5);
  CHECK(res.partner_sum == 6);
  CHECK(res.wall_partner_sum == 6);
  // Walls are partners also with partners_in_region (they are no bodies).
  const AxisBox corner{Vector3d::Zero(), Vector3d::Constant(0.5 * um)};
  const auto c = grains::analysis::mean_coordination(
      bed.s, bed.b, corner, {.walls = container, .partners_in_region = true});
  CHECK(c.bodies == 1);
  CHECK(c.mean == 3.0);
  CHECK_THROWS_WITH(
      grains::analysis::coordination_numbers(bed.s, bed.b.size(), {.walls = AxisBox{}}),
      grains_test::contains("walls"));
}

TEST_CASE("lateral gaps: each side wall to the nearest sphere surface", "[analysis][gaps]") {
  const AxisBox container{Vector3d::Zero(), Vector3d(4, 5, 6) * um};
  grains::SphereArrays s;
  Bed bed;
  bed.sphere(Vector3d(0.5, 2, 1) * um, 0.1 * um);    // x lo: 0.4 µm
  bed.sphere(Vector3d(3.3, 2, 1) * um, 0.2 * um);    // x hi: 4 - 3.5 = 0.5 µm
  bed.sphere(Vector3d(2, 0.35, 1) * um, 0.1 * um);   // y lo: 0.25 µm
  bed.sphere(Vector3d(2, 4.6, 5.9) * um, 0.3 * um);  // y hi: 5 - 4.9 = 0.1 µm (z is not read)
  bed.sphere(Vector3d(2, 2.5, 3) * um, 0.2 * um);    // in the middle: no gap
  const auto g = grains::analysis::lateral_gaps(bed.s, container);
  const double tol = 1e-12 * um;
  CHECK(std::abs(g.x_lo - 0.4 * um) <= tol);
  CHECK(std::abs(g.x_hi - 0.5 * um) <= tol);
  CHECK(std::abs(g.y_lo - 0.25 * um) <= tol);
  CHECK(std::abs(g.y_hi - 0.1 * um) <= tol);
  CHECK(g.min == g.y_hi);
  // A sphere into the wall: a negative gap.
  bed.sphere(Vector3d(0.05, 2, 1) * um, 0.1 * um);
  CHECK(std::abs(grains::analysis::lateral_gaps(bed.s, container).x_lo + 0.05 * um) <= tol);
  CHECK(std::abs(grains::analysis::lateral_gaps(bed.s, container).min + 0.05 * um) <= tol);
  // No sphere: NaN; a bad container or short array refused.
  CHECK(std::isnan(grains::analysis::lateral_gaps(s, container).min));
  CHECK_THROWS_WITH(grains::analysis::lateral_gaps(bed.s, AxisBox{}),
                    grains_test::contains("container"));
  auto short_s = bed.s;
  short_s.radius.pop_back();
  CHECK_THROWS_WITH(grains::analysis::lateral_gaps(short_s, container),
                    grains_test::contains("SphereArrays::radius"));
}

}  // namespace file_test_definitions
