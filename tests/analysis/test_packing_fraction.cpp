// Solid volume inside a box and the packing fraction, against independent numerical integration
// (nested adaptive Simpson of the analytic chord length) and closed forms.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <grains/analysis/packing_fraction.hpp>
#include <grains/analysis/sphere_box_volume.hpp>
#include <numbers>
#include <random>
#include <vector>

#include "grains_test.hpp"
#include "numeric_integration.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_packing_fraction {

using grains::analysis::AxisBox;

namespace {

struct Ball {
  Eigen::Vector3d c;
  double r;
};

constexpr double pi = std::numbers::pi;

// Length of {x : (x, y, z) in the union of the balls} ∩ [box.lo.x, box.hi.x].
double union_chord(const std::vector<Ball>& balls, const AxisBox& box, double y, double z) {
  std::array<std::pair<double, double>, 8> iv{};
  std::size_t n = 0;
  for (const Ball& b : balls) {
    const double w2 = b.r * b.r - (y - b.c.y()) * (y - b.c.y()) - (z - b.c.z()) * (z - b.c.z());
    if (w2 <= 0.0) continue;
    const double w = std::sqrt(w2);
    const double lo = std::max(b.c.x() - w, box.lo.x()), hi = std::min(b.c.x() + w, box.hi.x());
    if (hi > lo) iv[n++] = {lo, hi};
  }
  for (std::size_t k = 1; k < n; ++k)  // insertion sort: n <= 8
    for (std::size_t j = k; j > 0 && iv[j] < iv[j - 1]; --j) std::swap(iv[j], iv[j - 1]);
  double total = 0.0, cur_lo = 0.0, cur_hi = -1e300;
  for (std::size_t k = 0; k < n; ++k) {
    if (iv[k].first > cur_hi) {
      if (cur_hi > cur_lo) total += cur_hi - cur_lo;
      cur_lo = iv[k].first;
      cur_hi = iv[k].second;
    } else {
      cur_hi = std::max(cur_hi, iv[k].second);
    }
  }
  if (cur_hi > cur_lo) total += cur_hi - cur_lo;
  return total;
}

// Volume of (union of balls) ∩ box by nested adaptive quadrature in z and y, to abs. tol `tol`.
double numeric_volume(const std::vector<Ball>& balls, const AxisBox& box, double tol) {
  double ylo = 1e300, yhi = -1e300, zlo = 1e300, zhi = -1e300;
  for (const Ball& b : balls) {
    ylo = std::min(ylo, b.c.y() - b.r);
    yhi = std::max(yhi, b.c.y() + b.r);
    zlo = std::min(zlo, b.c.z() - b.r);
    zhi = std::max(zhi, b.c.z() + b.r);
  }
  ylo = std::max(ylo, box.lo.y());
  yhi = std::min(yhi, box.hi.y());
  zlo = std::max(zlo, box.lo.z());
  zhi = std::min(zhi, box.hi.z());
  if (!(yhi > ylo && zhi > zlo)) return 0.0;
  const double inner_tol = tol / (zhi - zlo);
  return grains_test::integrate(
      [&](double z) {
        return grains_test::integrate([&](double y) { return union_chord(balls, box, y, z); }, ylo,
                                      yhi, inner_tol);
      },
      zlo, zhi, tol);
}

// One ball, with the substitutions z = cz + r sin s, y = cy + rho sin t that remove the
// square-root ends of the chord, so the quadrature converges fast.
double numeric_ball_volume(const Ball& b, const AxisBox& box, double tol) {
  const auto asin_clamped = [](double v) { return std::asin(std::clamp(v, -1.0, 1.0)); };
  const double s0 = asin_clamped((box.lo.z() - b.c.z()) / b.r);
  const double s1 = asin_clamped((box.hi.z() - b.c.z()) / b.r);
  const std::vector<Ball> one{b};
  return grains_test::integrate(
      [&](double s) {
        const double z = b.c.z() + b.r * std::sin(s);
        const double rho = b.r * std::cos(s);
        if (rho <= 0.0) return 0.0;
        const double t0 = asin_clamped((box.lo.y() - b.c.y()) / rho);
        const double t1 = asin_clamped((box.hi.y() - b.c.y()) / rho);
        const double area = grains_test::integrate(
            [&](double t) {
              return union_chord(one, box, b.c.y() + rho * std::sin(t), z) * rho * std::cos(t);
            },
            t0, t1, tol / (b.r * pi));
        return area * b.r * std::cos(s);
      },
      s0, s1, tol);
}

// Lens B_i ∩ B_j ∩ box by nested adaptive quadrature of the lens chord, to abs. tol `tol`.
double numeric_lens_volume(const Ball& p, const Ball& q, const AxisBox& box, double tol) {
  const double ylo = std::max({p.c.y() - p.r, q.c.y() - q.r, box.lo.y()});
  const double yhi = std::min({p.c.y() + p.r, q.c.y() + q.r, box.hi.y()});
  const double zlo = std::max({p.c.z() - p.r, q.c.z() - q.r, box.lo.z()});
  const double zhi = std::min({p.c.z() + p.r, q.c.z() + q.r, box.hi.z()});
  if (!(yhi > ylo && zhi > zlo)) return 0.0;
  const auto chord = [&](double y, double z) {
    double lo = box.lo.x(), hi = box.hi.x();
    for (const Ball* b : {&p, &q}) {
      const double w2 =
          b->r * b->r - (y - b->c.y()) * (y - b->c.y()) - (z - b->c.z()) * (z - b->c.z());
      if (w2 <= 0.0) return 0.0;
      const double w = std::sqrt(w2);
      lo = std::max(lo, b->c.x() - w);
      hi = std::min(hi, b->c.x() + w);
    }
    return std::max(hi - lo, 0.0);
  };
  return grains_test::integrate(
      [&](double z) {
        return grains_test::integrate([&](double y) { return chord(y, z); }, ylo, yhi,
                                      tol / (zhi - zlo));
      },
      zlo, zhi, tol);
}

double ball_volume(double r) { return 4.0 / 3.0 * pi * r * r * r; }

// The paper's Σ2v(2π/3) triplet: b = 0.2 µm at the vertex, two a = 0.1 µm at d = 0.225 µm.
std::vector<Ball> triplet(const Eigen::Vector3d& com, const Eigen::Matrix3d& rot) {
  const double a = 0.1e-6, b = 0.2e-6, d = 0.225e-6, half = pi / 3.0;
  std::vector<Ball> balls{{Eigen::Vector3d::Zero(), b},
                          {Eigen::Vector3d(d * std::cos(half), d * std::sin(half), 0.0), a},
                          {Eigen::Vector3d(d * std::cos(half), -d * std::sin(half), 0.0), a}};
  for (Ball& ball : balls) ball.c = com + rot * ball.c;
  return balls;
}

grains::SphereArrays to_spheres(const std::vector<std::vector<Ball>>& bodies) {
  grains::SphereArrays s;
  std::size_t n = 0;
  for (const auto& b : bodies) n += b.size();
  s.resize(n);
  std::size_t k = 0;
  for (std::size_t b = 0; b < bodies.size(); ++b)
    for (const Ball& ball : bodies[b]) {
      s.x[k] = ball.c.x();
      s.y[k] = ball.c.y();
      s.z[k] = ball.c.z();
      s.radius[k] = ball.r;
      s.owner[k] = static_cast<std::uint32_t>(b);
      ++k;
    }
  return s;
}

}  // namespace

TEST_CASE("sphere inside a box: the whole ball, exactly", "[analysis][packing]") {
  const double r = 0.2e-6;
  const AxisBox box{{0, 0, 0}, {1e-6, 1e-6, 1e-6}};
  const double v = grains::analysis::sphere_box_volume({0.5e-6, 0.4e-6, 0.3e-6}, r, box);
  CHECK(std::abs(v - ball_volume(r)) <= 1e-15 * ball_volume(r));
  // Touching a face from inside is still whole; wholly outside is nothing.
  CHECK(grains::analysis::sphere_box_volume({0.2e-6, 0.5e-6, 0.5e-6}, r, box) == ball_volume(r));
  CHECK(grains::analysis::sphere_box_volume({1.2e-6, 0.5e-6, 0.5e-6}, r, box) == 0.0);
}

TEST_CASE("sphere cut by one, two and three faces, and by all six: closed form vs quadrature",
          "[analysis][packing]") {
  const double r = 0.3e-6;
  const double vb = ball_volume(r);
  const Eigen::Vector3d c(1e-6, 1e-6, 1e-6);
  struct Case {
    const char* name;
    AxisBox box;
  };
  const std::vector<Case> cases{
      {"one face", {{0, 0, 0.9e-6}, {2e-6, 2e-6, 2e-6}}},
      {"one face, beyond the centre", {{0, 0, 0}, {2e-6, 2e-6, 0.85e-6}}},
      {"two faces", {{0.8e-6, 0, 1.1e-6}, {2e-6, 2e-6, 2e-6}}},
      {"three faces", {{0.9e-6, 1.05e-6, 0.75e-6}, {2e-6, 2e-6, 2e-6}}},
      {"three faces, corner outside", {{0, 0, 0}, {0.95e-6, 0.8e-6, 1.2e-6}}},
      {"six faces", {{0.85e-6, 0.8e-6, 0.9e-6}, {1.2e-6, 1.1e-6, 1.25e-6}}},
  };
  for (const Case& k : cases) {
    INFO(k.name);
    const double exact = grains::analysis::sphere_box_volume(c, r, k.box);
    const double numeric = numeric_ball_volume({c, r}, k.box, 1e-12 * vb);
    CHECK(std::abs(exact - numeric) <= 1e-9 * vb);
    CHECK(exact > 0.0);
  }
  // One face 0.1 µm below the centre: the ball less the cap of height h = r - 0.1 µm below it.
  const double h = r - 0.1e-6;
  CHECK(std::abs(grains::analysis::sphere_box_volume(c, r, cases[0].box) -
                 (vb - pi * h * h * (r - h / 3.0))) <= 1e-13 * vb);
}

TEST_CASE("random spheres and boxes against quadrature", "[analysis][packing]") {
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 10; ++trial) {
    const double r = 1e-6 * (0.2 + 0.1 * (u(rng) + 1.0));
    const Eigen::Vector3d c(1e-6 * u(rng), 1e-6 * u(rng), 1e-6 * u(rng));
    AxisBox box;
    for (int k = 0; k < 3; ++k) {
      const double a = c[k] + 0.4e-6 * u(rng), b = c[k] + 0.4e-6 * u(rng);
      box.lo[k] = std::min(a, b);
      box.hi[k] = std::max(a, b) + 0.05e-6;
    }
    INFO("trial " << trial);
    const double vb = ball_volume(r);
    CHECK(std::abs(grains::analysis::sphere_box_volume(c, r, box) -
                   numeric_ball_volume({c, r}, box, 1e-12 * vb)) <= 1e-9 * vb);
  }
}

TEST_CASE("triplet union inside a box: 39.85e-21 m^3 and the scene's closed form",
          "[analysis][packing]") {
  const double a = 0.1e-6, b = 0.2e-6, d = 0.225e-6;
  const double closed = 4.0 * pi / 3.0 * (2 * a * a * a + b * b * b) -
                        pi * (a + b - d) * (a + b - d) *
                            (d * d + 2 * a * d - 3 * a * a + 2 * b * d + 6 * a * b - 3 * b * b) /
                            (6.0 * d);
  const Eigen::Matrix3d rot =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const auto spheres = to_spheres({triplet({1e-6, 1e-6, 1e-6}, rot)});
  const AxisBox box{{0, 0, 0}, {2e-6, 2e-6, 2e-6}};
  std::vector<double> scratch;
  const auto v = grains::analysis::body_box_volume(spheres, {0, 3}, box, 1e-6, scratch);
  CHECK(v.error_bound == 0.0);
  CHECK(std::abs(v.value - closed) <= 1e-13 * closed);
  CHECK(std::abs(v.value - 39.85e-21) <= 0.005e-21);
}

TEST_CASE("triplet cut by box faces: bracketed lens within its bound of quadrature",
          "[analysis][packing]") {
  std::mt19937_64 rng(777);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const AxisBox box{{0, 0, 0}, {2e-6, 2e-6, 2e-6}};
  std::vector<double> scratch;
  int straddled = 0;
  for (int trial = 0; trial < 6; ++trial) {
    const Eigen::Matrix3d rot =
        Eigen::AngleAxisd(3.0 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())
            .toRotationMatrix();
    // Centre close to a face (trial 0-3), an edge (4) or a corner (5), so lenses are cut.
    Eigen::Vector3d com(1e-6, 1e-6, 0.08e-6 * u(rng));
    if (trial >= 4) com.x() = 2e-6 + 0.08e-6 * u(rng);
    if (trial >= 5) com.y() = 0.08e-6 * u(rng);
    const auto balls = triplet(com, rot);
    const auto spheres = to_spheres({balls});
    std::size_t straddling = 0;
    const auto v =
        grains::analysis::body_box_volume(spheres, {0, 3}, box, 1e-6, scratch, &straddling);
    straddled += static_cast<int>(straddling);
    // Independent reference: the exact single-sphere volumes (tested above) less the two lenses
    // (large-small), each by quadrature of its own chord. Its square-root edges cap that
    // quadrature's accuracy: on a whole lens (trial 2, closed form known) it errs by 2e-9 of the
    // lens volume, hence the 1e-8 allowance beside the guaranteed bound.
    const double lens = 1.02e-21;
    double reference = 0.0;
    for (const Ball& b : balls) reference += grains::analysis::sphere_box_volume(b.c, b.r, box);
    for (int k = 1; k <= 2; ++k)
      reference -= numeric_lens_volume(balls[0], balls[k], box, 1e-11 * lens);
    INFO("trial " << trial << " value - reference " << (v.value - reference) / lens
                  << " lens volumes, bound " << v.error_bound / lens);
    CHECK(std::abs(v.value - reference) <= v.error_bound + 1e-8 * lens);
    CHECK(v.error_bound <= 1e-6 * 2.0 * lens);
    // The whole body by quadrature of the union chord, a coarser but fully independent check.
    const double scale = 39.85e-21;
    CHECK(std::abs(v.value - numeric_volume(balls, box, 1e-10 * scale)) <= 1e-7 * scale);
  }
  CHECK(straddled >= 3);
}

namespace {
grains::BodyArrays bodies_at(const std::vector<Eigen::Vector3d>& com) {
  grains::BodyArrays b;
  b.resize(com.size());
  for (std::size_t i = 0; i < com.size(); ++i) b.set_position(i, com[i]);
  return b;
}
}  // namespace

TEST_CASE("packing_fraction: virtual box, top layer and exact phi", "[analysis][packing]") {
  const double r = 0.25e-6;
  const AxisBox container{{0, 0, 0}, {4e-6, 4e-6, 6e-6}};
  // Four single-sphere bodies: two columns (edge 2 µm), tops at 3 µm and 2 µm; one sphere is cut
  // by the virtual wall x = 0.3 µm at its centre (half inside).
  const std::vector<Eigen::Vector3d> com{
      {1e-6, 1e-6, 1e-6}, {1.2e-6, 1.1e-6, 3e-6}, {3e-6, 3e-6, 2e-6}, {0.3e-6, 3e-6, 1e-6}};
  std::vector<std::vector<Ball>> balls;
  for (const auto& c : com) balls.push_back({{c, r}});
  const auto spheres = to_spheres(balls);
  const auto bodies = bodies_at(com);
  const auto res = grains::analysis::packing_fraction(
      spheres, bodies, container, {.wall_inset = 0.3e-6, .column_width = 1.7e-6});
  // Columns of 1.7 µm from x, y = 0.3 µm: (0,0) holds bodies 0 and 1 (top 3 µm), (1,1) body 2
  // (2 µm), (0,1) body 3 (1 µm): mean 2 µm.
  CHECK(res.top_layer_columns == 3);
  CHECK(std::abs(res.top_layer_height - 2e-6) <= 1e-15 * 2e-6);
  CHECK(res.region.hi.z() == res.top_layer_height);
  CHECK(res.region.lo.x() == 0.3e-6);
  // Inside (z top 2 µm): body 0 whole, body 1 not at all (z 2.75..3.25), body 2 half (centre on
  // the top), body 3 half (centre on the wall x = 0.3 µm).
  const double vb = ball_volume(r);
  const double expected = (vb + 0.5 * vb + 0.5 * vb) / (3.4e-6 * 3.4e-6 * (2e-6 - 0.3e-6));
  CHECK(std::abs(res.phi - expected) <= 1e-13 * expected);
  CHECK(res.phi_error_bound == 0.0);

  const auto explicit_top = grains::analysis::packing_fraction(
      spheres, bodies, container, {.wall_inset = 0.3e-6, .top_height = 5e-6});
  const double expected_all = (vb + vb + vb + 0.5 * vb) / (3.4e-6 * 3.4e-6 * 4.7e-6);
  CHECK(std::abs(explicit_top.phi - expected_all) <= 1e-13 * expected_all);
}

TEST_CASE(
    "packing_fraction: the bodies' volumes split and computed out of order give the same bits",
    "[analysis][packing]") {
  // 400 random triplets in a 4 um cube, many cut by the virtual walls and the top: a map that
  // computes the second half first, then the first (as two ranks would, each its share), returns
  // what InOrder does, and the sums over it are the same bits.
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::vector<Ball>> balls;
  std::vector<Eigen::Vector3d> com;
  for (int k = 0; k < 400; ++k) {
    com.emplace_back(4e-6 * u(rng), 4e-6 * u(rng), 4e-6 * u(rng));
    const Eigen::Vector3d axis = Eigen::Vector3d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
    const Eigen::Matrix3d rot =
        Eigen::AngleAxisd(2.0 * pi * u(rng), axis.normalized()).toRotationMatrix();
    balls.push_back(triplet(com.back(), rot));
  }
  const auto spheres = to_spheres(balls);
  const auto bodies = bodies_at(com);
  const AxisBox container{{0, 0, 0}, {4e-6, 4e-6, 4e-6}};
  const grains::analysis::PackingFractionOptions o{.wall_inset = 0.3e-6};
  const auto in_order = grains::analysis::packing_fraction(spheres, bodies, container, o);
  std::size_t calls = 0;
  const auto split = [&](std::size_t n, auto&& volume) {
    std::vector<grains::analysis::BodyBoxVolume> out(n);
    for (std::size_t b = n / 2; b < n; ++b, ++calls) out[b] = volume(b);
    for (std::size_t b = 0; b < n / 2; ++b, ++calls) out[b] = volume(b);
    return out;
  };
  const auto shared = grains::analysis::packing_fraction(spheres, bodies, container, o, split);
  CHECK(calls == com.size());
  CHECK(in_order.straddling_lenses > 20);  // the bracketed lenses are among those split
  CHECK(shared.straddling_lenses == in_order.straddling_lenses);
  CHECK(shared.solid_volume == in_order.solid_volume);
  CHECK(shared.solid_volume_error_bound == in_order.solid_volume_error_bound);
  CHECK(shared.phi == in_order.phi);
  CHECK(shared.phi_whole_bodies == in_order.phi_whole_bodies);
  // A map that loses a body is refused, naming the counts.
  const auto short_map = [](std::size_t n, auto&& volume) {
    std::vector<grains::analysis::BodyBoxVolume> out;
    for (std::size_t b = 0; b + 1 < n; ++b) out.push_back(volume(b));
    return out;
  };
  CHECK_THROWS_WITH(grains::analysis::packing_fraction(spheres, bodies, container, o, short_map),
                    grains_test::contains("399 volumes for 400 bodies"));
}

TEST_CASE("packing_fraction refuses bad input", "[analysis][packing]") {
  const AxisBox container{{0, 0, 0}, {1e-6, 1e-6, 1e-6}};
  const auto spheres = to_spheres({{{{0.5e-6, 0.5e-6, 0.5e-6}, 0.1e-6}}});
  const auto bodies = bodies_at({{0.5e-6, 0.5e-6, 0.5e-6}});
  CHECK_THROWS_WITH(
      grains::analysis::packing_fraction(spheres, bodies, container, {.wall_inset = 0.6e-6}),
      grains_test::contains("lo < hi"));
  CHECK_THROWS_WITH(
      grains::analysis::packing_fraction(spheres, bodies, container, {.wall_inset = -1.0}),
      grains_test::contains("wall_inset"));
  // Three mutually overlapping spheres in one body: the pairwise formula would not be exact.
  const auto triple = to_spheres({{{{0.5e-6, 0.5e-6, 0.5e-6}, 0.1e-6},
                                   {{0.55e-6, 0.5e-6, 0.5e-6}, 0.1e-6},
                                   {{0.5e-6, 0.55e-6, 0.5e-6}, 0.1e-6}}});
  CHECK_THROWS_WITH(
      grains::analysis::packing_fraction(triple, bodies, container, {.top_height = 1e-6}),
      grains_test::contains("pairwise"));
  // Arrays filled by hand with one missing entry are refused, naming the array.
  auto short_spheres = spheres;
  short_spheres.z.clear();
  CHECK_THROWS_WITH(grains::analysis::packing_fraction(short_spheres, bodies, container),
                    grains_test::contains("SphereArrays::z has 0 entries, x has 1"));
  auto short_bodies = bodies;
  short_bodies.y.clear();
  CHECK_THROWS_WITH(grains::analysis::packing_fraction(spheres, short_bodies, container),
                    grains_test::contains("BodyArrays::y has 0 entries, x has 1"));
  // Read with an explicit top too: the whole-bodies count needs the body centres.
  CHECK_THROWS_WITH(
      grains::analysis::packing_fraction(spheres, short_bodies, container, {.top_height = 1e-6}),
      grains_test::contains("BodyArrays::y has 0 entries, x has 1"));
  // Walls far larger than the packing (a unit slip): the dense grid of top-layer columns is refused
  // before it is sized (was: an overflowing size and a heap overrun, found by the flag fuzzer).
  const AxisBox huge{{0, 0, 0}, {1e300, 1e300, 1e300}};
  CHECK_THROWS_WITH(grains::analysis::packing_fraction(spheres, bodies, huge),
                    grains_test::contains("columns of") &&
                        grains_test::contains("are the walls those of the packing"));
}

TEST_CASE("lens along a box edge: rounding noise in empty slices does not spoil the bound",
          "[analysis][packing]") {
  // A large-small lens of a bed's corner triplet, cut by the faces x = 0.3 µm and z = 0.3 µm;
  // slices beyond its support once carried a 4e-16 rounding residue that stalled the bounds.
  const AxisBox box{{3e-7, 3e-7, 3e-7}, {5.2e-6, 5.2e-6, 1.5903e-05}};
  const Ball big{{2.8886008222602252e-07, 3.6158025551676717e-06, 2.735079513910344e-07}, 0.2e-6};
  const Ball small{{2.8906252569147029e-07, 3.831978138001058e-06, 2.1111342916921674e-07}, 0.1e-6};
  const double lens = grains::analysis::lens_volume(big.c, big.r, small.c, small.r);
  std::vector<double> scratch;
  for (const double tol : {1e-3, 1e-6}) {
    const auto v =
        grains::analysis::lens_box_volume(big.c, big.r, small.c, small.r, box, tol, scratch);
    INFO("tolerance " << tol << " value " << v.value / lens << " bound " << v.error_bound / lens);
    CHECK(v.error_bound <= tol * lens);
    CHECK(std::abs(v.value - numeric_lens_volume(big, small, box, 1e-11 * lens)) <=
          v.error_bound + 1e-8 * lens);
  }
}

}  // namespace file_test_packing_fraction
