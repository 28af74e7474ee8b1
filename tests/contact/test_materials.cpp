// Several materials (grains::Materials): the mixing rules against Hertz's and Mindlin's moduli of
// two bodies, impacts between two materials and on a wall of a third against the analytic Hertz
// answers, a measured pair law, the lane kernel over mixed pairs against force(), one material
// against the law itself (the same bits), and the refusals.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <grains/boundary/box_walls.hpp>
#include <grains/boundary/gravity.hpp>
#include <grains/contact/contact_model.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/contact/materials.hpp>
#include <grains/contact/parts/hooke.hpp>
#include <grains/contact/parts/none.hpp>
#include <grains/drivers/collision.hpp>
#include <grains/neighbor/linked_cells.hpp>
#include <grains/rotation/implicit_quaternion_leapfrog.hpp>
#include <grains/simulation.hpp>
#include <memory>
#include <random>
#include <vector>

#include "grains_test.hpp"
#include "step/fingerprint.hpp"
#include "step/particles.hpp"
#include "step/pile.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_materials {

using namespace grains;
using contact::CollisionSetup;
using contact::CollisionSphere;

namespace {
HertzMindlin material(double young, double nu, double e, double mu = 0.0) {
  return HertzMindlin{.young_modulus = young,
                      .poisson_ratio = nu,
                      .friction = mu,
                      .restitution = e,
                      .steps_per_contact = 100.0};
}
/// E* and G* of two materials, from Hertz's and Mindlin's compliances (independent of the code).
double pair_modulus(const HertzMindlin& a, const HertzMindlin& b) {
  return 1.0 / ((1 - a.poisson_ratio * a.poisson_ratio) / a.young_modulus +
                (1 - b.poisson_ratio * b.poisson_ratio) / b.young_modulus);
}
double pair_shear_modulus(const HertzMindlin& a, const HertzMindlin& b) {
  auto g = [](const HertzMindlin& m) { return m.young_modulus / (2 * (1 + m.poisson_ratio)); };
  return 1.0 / ((2 - a.poisson_ratio) / g(a) + (2 - b.poisson_ratio) / g(b));
}
double relative(double a, double b) { return std::abs(a - b) / std::abs(b); }
using grains_test::close;
}  // namespace

TEST_CASE("the mixed material has the pair's Hertz modulus E* and Mindlin modulus G*",
          "[contact][materials]") {
  const HertzMindlin glass = material(6.3e10, 0.24, 0.9), rubber = material(1e7, 0.49, 0.5),
                     steel = material(2.1e11, 0.3, 0.8), auxetic = material(1e9, -0.5, 0.7);
  for (const auto& [a, b] :
       {std::pair{glass, rubber}, {glass, steel}, {rubber, steel}, {steel, auxetic}}) {
    const HertzMindlin m = HertzMindlin::mix(a, b);
    INFO("Y = " << m.young_modulus << " nu = " << m.poisson_ratio);
    REQUIRE(relative(m.effective_modulus(), pair_modulus(a, b)) < 1e-14);
    // The same-material G* = G / (2 (2 - nu)) of the equivalent.
    REQUIRE(relative(m.shear_modulus() / (2 * (2 - m.poisson_ratio)), pair_shear_modulus(a, b)) <
            1e-13);
    REQUIRE(m.poisson_ratio > -1.0);
    REQUIRE(m.poisson_ratio < 0.5);
    REQUIRE(*m.restitution == 0.5 * (*a.restitution + *b.restitution));
    const HertzMindlin r = HertzMindlin::mix(b, a);  // the rule is symmetric, to the bit
    REQUIRE(r.young_modulus == m.young_modulus);
    REQUIRE(r.poisson_ratio == m.poisson_ratio);
  }
  // One material mixed with itself is itself.
  const HertzMindlin self = HertzMindlin::mix(glass, glass);
  REQUIRE(self.young_modulus == glass.young_modulus);
  REQUIRE(self.poisson_ratio == glass.poisson_ratio);
  // Hooke's springs in series: 2 k_a k_b / (k_a + k_b).
  REQUIRE(relative(contact::Hooke::mix({1e3}, {3e3}).stiffness, 1.5e3) < 1e-15);
}

TEST_CASE(
    "an impact between two materials lasts Hertz's time with the pair's E*, and gives the mean e",
    "[contact][materials]") {
  // Glass on rubber: E* is set by the rubber (6.7e6 Pa, against 3.3e10 for glass on glass).
  const HertzMindlin glass = material(6.3e10, 0.24, 0.9), rubber = material(1e7, 0.49, 0.5);
  Materials<HertzMindlin> law{{glass, rubber}};
  const double rho = 2500.0, v = 0.05, r1 = 1e-6, r2 = 2e-6;
  for (const auto& [m1, m2] : {std::pair{0u, 1u}, {1u, 0u}}) {
    CollisionSetup s{
        .radius1 = r1, .radius2 = r2, .density = rho, .speed = v, .material1 = m1, .material2 = m2};
    const auto r = contact::simulate_collision(law, s);
    const double ma = rho * 4.0 / 3.0 * M_PI * r1 * r1 * r1,
                 mb = rho * 4.0 / 3.0 * M_PI * r2 * r2 * r2;
    const double ms = ma * mb / (ma + mb), rs = r1 * r2 / (r1 + r2),
                 es = pair_modulus(glass, rubber);
    const double tc = 2.868 * std::pow(ms * ms / (rs * es * es * v), 0.2);
    const double dm = std::pow(15 * ms * v * v / (16 * es * std::sqrt(rs)), 0.4);
    INFO("materials " << m1 << ", " << m2 << ": t_c " << r.contact_duration << " (Hertz " << tc
                      << "), e " << r.restitution_normal << ", max overlap " << r.max_overlap
                      << " (elastic " << dm << ")");
    REQUIRE(r.separated);
    REQUIRE(relative(r.restitution_normal, 0.7) < 0.01);
    // Damped: the contact is longer and shallower than the elastic one, by a few per cent at e =
    // 0.7.
    REQUIRE(r.contact_duration > tc);
    REQUIRE(r.contact_duration < 1.1 * tc);
    REQUIRE(r.max_overlap < dm);
    REQUIRE(r.max_overlap > 0.85 * dm);
  }
  // Elastic materials: Hertz's duration and overlap to the step's accuracy.
  Materials<HertzMindlin> elastic{{material(6.3e10, 0.24, 1.0), material(1e7, 0.49, 1.0)}};
  CollisionSetup s{
      .radius1 = r1, .radius2 = r2, .density = rho, .speed = v, .material1 = 0, .material2 = 1};
  const auto r = contact::simulate_collision(elastic, s);
  const double ma = rho * 4.0 / 3.0 * M_PI * r1 * r1 * r1,
               mb = rho * 4.0 / 3.0 * M_PI * r2 * r2 * r2;
  const double ms = ma * mb / (ma + mb), rs = r1 * r2 / (r1 + r2), es = pair_modulus(glass, rubber);
  REQUIRE(relative(r.contact_duration, 2.868 * std::pow(ms * ms / (rs * es * es * v), 0.2)) <
          0.005);
  REQUIRE(relative(r.max_overlap, std::pow(15 * ms * v * v / (16 * es * std::sqrt(rs)), 0.4)) <
          0.005);
  REQUIRE(std::abs(r.restitution_normal - 1.0) < 2e-3);
}

TEST_CASE("a pair law given with set_pair replaces the mixing rule", "[contact][materials]") {
  Materials<HertzMindlin> law{{material(1e8, 0.3, 0.9), material(1e8, 0.3, 0.8)}};
  law.set_pair(1, 0, material(1e8, 0.3, 0.3));
  for (const auto& [m1, m2, e] :
       {std::tuple{0u, 1u, 0.3}, {1u, 0u, 0.3}, {0u, 0u, 0.9}, {1u, 1u, 0.8}}) {
    CollisionSetup s{.radius1 = 1e-7,
                     .radius2 = 1e-7,
                     .density = 1672.91,
                     .speed = 0.02,
                     .material1 = m1,
                     .material2 = m2};
    const auto r = contact::simulate_collision(law, s);
    INFO(m1 << " on " << m2 << ": e = " << r.restitution_normal);
    REQUIRE(relative(r.restitution_normal, e) < 0.01);
  }
}

TEST_CASE("a sphere on a wall of its own material: Hertz with the pair's E*, m* = m, R* = r",
          "[contact][materials][walls]") {
  const HertzMindlin soft = material(1e8, 0.3, 1.0), stiff = material(2.1e11, 0.3, 1.0);
  Materials<HertzMindlin> law{{soft, stiff}};
  law.wall_material = 1;
  using S = Simulation<CollisionSphere, Materials<HertzMindlin>, BoxWalls>;
  const double r = 1e-6, rho = 2500.0, v = 0.1, m = rho * 4.0 / 3.0 * M_PI * r * r * r;
  S sim(law, BoxWalls{.lower = {-1e-5, -1e-5, 0.0}, .upper = {1e-5, 1e-5, 1e-5}});
  sim.add_particle(CollisionSphere{r, rho}, {0, 0, 1.01 * r}, Eigen::Quaterniond::Identity(),
                   {0, 0, -v});
  sim.set_expected_impact_speed(v);
  sim.set_time_step(sim.time_step_limit().max_dt);
  sim.initialize();
  const double es = pair_modulus(soft, stiff);
  const double tc = 2.868 * std::pow(m * m / (r * es * es * v), 0.2);
  const double dm = std::pow(15 * m * v * v / (16 * es * std::sqrt(r)), 0.4);
  double gap_prev = sim.bodies().z[0] - r, t_in = -1.0, t_out = -1.0, deepest = 0.0;
  for (int k = 0; k < 100000 && t_out < 0.0; ++k) {
    sim.step();
    const double gap = sim.bodies().z[0] - r;
    deepest = std::max(deepest, -gap);
    const double t_cross = sim.time() - sim.time_step() * gap / (gap - gap_prev);
    if (t_in < 0.0 && gap < 0.0) t_in = t_cross;
    if (t_in >= 0.0 && gap >= 0.0 && gap_prev < 0.0) t_out = t_cross;
    gap_prev = gap;
  }
  INFO("t_c " << t_out - t_in << " (Hertz " << tc << "), overlap " << deepest << " (" << dm << ")");
  REQUIRE(t_out > 0.0);
  REQUIRE(relative(t_out - t_in, tc) < 0.005);
  REQUIRE(relative(deepest, dm) < 0.005);
  REQUIRE(relative(sim.bodies().vz[0], v) < 2e-3);
  // The same sphere on a wall of its own material is slower and deeper: the wall's material counts.
  REQUIRE(std::pow(15 * m * v * v / (16 * soft.effective_modulus() * std::sqrt(r)), 0.4) >
          1.2 * dm);
}

TEST_CASE(
    "the lane kernel over contacts of mixed pairs gives each what force() gives it alone, to "
    "rounding",
    "[contact][materials][lanes]") {
  Materials<HertzMindlin> law{
      {material(1e8, 0.3, 0.5, 0.3), material(3e9, 0.2, 0.9, 0.5), material(5e7, 0.45, 0.7, 0.1)}};
  law.wall_material = 2;
  const auto k = law.prepared();
  const std::size_t n = 61;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<std::uint32_t> pick(0, 8);
  std::vector<double> nx(n), ny(n), nz(n), d(n), rs(n), ms(n), vx(n), vy(n), vz(n);
  std::vector<double> fx(n), fy(n), fz(n), el(n), dd(n), fd(n);
  std::vector<std::uint32_t> pair(n);
  constexpr std::size_t fields = sizeof(HertzMindlin::History) / sizeof(double);
  std::vector<double> columns(fields * n, 0.0);
  std::vector<HertzMindlin::History> alone(n);
  for (int step = 0; step < 5; ++step) {
    for (std::size_t i = 0; i < n; ++i) {
      Eigen::Vector3d nn(u(rng), u(rng), u(rng));
      nn.normalize();
      nx[i] = nn.x(), ny[i] = nn.y(), nz[i] = nn.z();
      d[i] = 1e-9 * (1.0 + u(rng)) + 1e-11;
      rs[i] = 5e-8, ms[i] = 3e-18;
      vx[i] = 0.01 * u(rng), vy[i] = 0.01 * u(rng), vz[i] = 0.01 * u(rng);
      // Pairs at random (gathered pair by pair), in runs of 3 (the same) and of 9 (in place).
      pair[i] = step == 0 ? pick(rng) : step == 1 ? (i / 3) % 9 : (i / 9) % 9;
    }
    ContactLanes lanes{n,         nx.data(),      ny.data(), nz.data(),  d.data(),
                       rs.data(), ms.data(),      vx.data(), vy.data(),  vz.data(),
                       fx.data(), fy.data(),      fz.data(), el.data(),  dd.data(),
                       fd.data(), columns.data(), n,         pair.data()};
    k.force_lanes(lanes, 1e-10);
    for (std::size_t i = 0; i < n; ++i) {
      const ContactPoint p{{nx[i], ny[i], nz[i]}, d[i],   rs[i], ms[i],
                           {vx[i], vy[i], vz[i]}, pair[i]};
      const ContactForce f = k.force(p, alone[i], 1e-10);
      INFO("step " << step << " contact " << i << " pair " << pair[i]);
      // To rounding, as the one-material lanes (tests/contact/test_contact_lanes.cpp): a lane in
      // a SIMD register and a lane alone may round differently.
      const double fs = 1e-6, es = 1e-16;  // the contacts' force [N] and energy [J] scales
      REQUIRE(close(f.force.x(), fx[i], 1e-12, fs));
      REQUIRE(close(f.force.y(), fy[i], 1e-12, fs));
      REQUIRE(close(f.force.z(), fz[i], 1e-12, fs));
      REQUIRE(close(f.elastic_energy, el[i], 1e-12, es));
      REQUIRE(close(f.damping_dissipated, dd[i], 1e-12, es));
      REQUIRE(close(f.friction_dissipated, fd[i], 1e-10, es));
      // The history the lanes kept is the one force() keeps (each field on its own scale).
      const auto alone_columns = std::bit_cast<std::array<double, fields>>(alone[i]);
      for (std::size_t q = 0; q < fields; ++q) {
        double scale = 0.0;
        for (std::size_t j = 0; j < n; ++j) scale = std::max(scale, std::abs(columns[q * n + j]));
        REQUIRE(close(columns[q * n + i], alone_columns[q], 1e-10, scale));
      }
    }
  }
  // The table's entries are the pair laws.
  auto h = HertzMindlin::History{};
  const ContactPoint p{{0, 0, 1}, 1e-9, 5e-8, 3e-18, {0, 0, -0.01}, k.pair(0, 2)};
  const ContactForce mixed = k.force(p, h, 1e-10);
  h = {};
  const ContactForce direct = law.pair_law(2, 0).force(p, h, 1e-10);
  REQUIRE(mixed.force == direct.force);
  REQUIRE(k.wall_pair(1) == k.pair(1, 2));
  REQUIRE(k.pair(2, 0) == k.pair(0, 2));  // one index per pair, either order
}

TEST_CASE("one material is the law itself: the same trajectory to the bit",
          "[contact][materials][step]") {
  const int n = 36;
  auto plain = test::pile_scene(test::pile_law(), n);
  auto one = test::pile_scene(Materials<HertzMindlin>{{test::pile_law()}}, n);
  test::place_jammed(*plain, n, test::shuffled_cells(n));
  test::place_jammed(*one, n, test::shuffled_cells(n));
  REQUIRE(plain->time_step() == one->time_step());
  std::size_t contacts = 0, wall_contacts = 0;
  for (int k = 0; k < 40; ++k) {  // contacts summed over the samples
    plain->run(50);
    one->run(50);
    REQUIRE(test::fingerprint(*plain) == test::fingerprint(*one));
    contacts += plain->contact_count();
    wall_contacts += plain->wall_contact_count();
  }
  INFO("contacts " << contacts << ", wall contacts " << wall_contacts << " in 40 samples");
  REQUIRE(contacts > 100);
  REQUIRE(wall_contacts > 40);
}

TEST_CASE(
    "two spheres of two materials at rest on a wall of a third: each contact at its static Hertz "
    "overlap",
    "[contact][materials][walls]") {
  // A column under gravity: the wall carries 2 m g with the pair (0, wall), the spheres' contact
  // m g with the pair (0, 1) and R* = r / 2; at rest F = 4/3 E* sqrt(R*) d^{3/2}.
  const HertzMindlin a = material(1e8, 0.3, 0.5), b = material(4e8, 0.4, 0.5),
                     floor = material(2.1e11, 0.3, 0.5);
  Materials<HertzMindlin> law{{a, b, floor}};
  law.wall_material = 2;
  using S = Simulation<CollisionSphere, Materials<HertzMindlin>, BoxWalls, Gravity>;
  const double r = 1e-6, rho = 2500.0, g = 1e4, m = rho * 4.0 / 3.0 * M_PI * r * r * r;
  S sim(law, BoxWalls{.lower = {-1e-5, -1e-5, 0.0}, .upper = {1e-5, 1e-5, 1e-5}},
        Gravity{{0, 0, -g}});
  sim.add_particle(CollisionSphere{r, rho}, {0, 0, r});
  sim.add_particle(CollisionSphere{r, rho}, {0, 0, 3 * r});
  sim.set_material(1, 1);
  sim.set_expected_impact_speed(1e-3);
  sim.set_time_step(sim.time_step_limit().max_dt);
  sim.initialize();
  const double d_wall =
      std::pow(3 * 2 * m * g / (4 * pair_modulus(a, floor) * std::sqrt(r)), 2.0 / 3.0);
  const double d_pair =
      std::pow(3 * m * g / (4 * pair_modulus(a, b) * std::sqrt(0.5 * r)), 2.0 / 3.0);
  const auto& B = sim.bodies();
  std::size_t steps = 0;
  for (; steps < 200000; steps += 100) {
    sim.run(100);
    if (std::abs(B.vz[0]) + std::abs(B.vz[1]) < 1e-9 * std::sqrt(g * d_wall)) break;
  }
  const double wall_overlap = r - B.z[0], pair_overlap = 2 * r - (B.z[1] - B.z[0]);
  INFO("after " << steps << " steps: wall " << wall_overlap << " (" << d_wall << "), pair "
                << pair_overlap << " (" << d_pair << ")");
  REQUIRE(steps < 200000);
  REQUIRE(relative(wall_overlap, d_wall) < 1e-6);
  REQUIRE(relative(pair_overlap, d_pair) < 1e-6);
  // With the spheres' own material on both contacts the overlaps would differ by far.
  REQUIRE(relative(d_wall, std::pow(3 * 2 * m * g / (4 * a.effective_modulus() * std::sqrt(r)),
                                    2.0 / 3.0)) > 0.3);
}

TEST_CASE(
    "a pile of two materials in a box of a third: the step is the stiffest pair's that can touch",
    "[contact][materials][step]") {
  HertzMindlin a = test::pile_law(), b = test::pile_law(), wall = test::pile_law();
  b.young_modulus = 4e8;
  wall.young_modulus = 1e10;
  Materials<HertzMindlin> law{{a, b, wall}};
  law.wall_material = 2;
  const int n = 36;
  auto s = test::pile_scene(law, n);
  test::place_jammed(*s, n, test::shuffled_cells(n));
  for (int i = 0; i < n; ++i) s->set_material(i, i % 2);
  REQUIRE(s->material(3) == 1);
  const TimeStepLimit limit = s->time_step_limit();
  INFO(limit.term << ": " << limit.detail);
  // Material b on the stiff wall; no contact of two wall-material spheres exists to limit it.
  REQUIRE_THAT(limit.detail, grains_test::contains("materials 1 and 2: sphere-wall"));
  s->set_time_step(1.01 * limit.max_dt);
  REQUIRE_THROWS_AS(s->initialize(), UnsafeTimeStep);
  s->set_time_step(0.5 * limit.max_dt);
  std::size_t contacts = 0, wall_contacts = 0;
  for (int k = 0; k < 40; ++k) {  // contacts summed over the samples
    s->run(50);
    contacts += s->contact_count();
    wall_contacts += s->wall_contact_count();
  }
  INFO("contacts " << contacts << ", wall contacts " << wall_contacts << " in 40 samples");
  REQUIRE(contacts > 100);
  REQUIRE(wall_contacts > 40);
  // A material no body uses does not limit the step; once a body has it, it does.
  Materials<HertzMindlin> spare = law;
  HertzMindlin diamond = test::pile_law();
  diamond.young_modulus = 1e12;
  spare.materials.push_back(diamond);
  auto t = test::pile_scene(spare, n);
  test::place_jammed(*t, n, test::shuffled_cells(n));
  for (int i = 0; i < n; ++i) t->set_material(i, i % 2);
  REQUIRE(t->time_step_limit().max_dt == limit.max_dt);
  t->set_material(0, 3);
  REQUIRE(t->time_step_limit().max_dt < 0.5 * limit.max_dt);
  REQUIRE_THAT(t->time_step_limit().detail, grains_test::contains("material"));
}

TEST_CASE("bad materials are refused by name before any work", "[contact][materials][validation]") {
  using S = Simulation<CollisionSphere, Materials<HertzMindlin>, BoxWalls>;
  const BoxWalls box{.lower = {0, 0, 0}, .upper = {1e-5, 1e-5, 1e-5}};
  auto refused = [&](const Materials<HertzMindlin>& law, const std::string& words) {
    REQUIRE_THROWS_AS(S(law, box), std::invalid_argument);
    REQUIRE_THROWS_WITH(S(law, box), grains_test::contains(words));
  };
  const HertzMindlin ok = material(1e8, 0.3, 0.5);
  refused(Materials<HertzMindlin>{}, "no materials");
  HertzMindlin bad = ok;
  bad.poisson_ratio = 0.7;
  refused(Materials<HertzMindlin>{{ok, bad}}, "material 1: grains::contact::Hertz: poisson_ratio");
  Materials<HertzMindlin> walls{{ok}};
  walls.wall_material = 1;
  refused(walls, "wall_material = 1 names no material (there are 1");
  HertzMindlin viscous = ok;
  viscous.restitution.reset();
  viscous.gamma_n = 1e-9;
  refused(Materials<HertzMindlin>{{ok, viscous}},
          "materials 0 and 1: grains::Materials: one material gives its "
          "damping as gamma_n and another as restitution");
  HertzMindlin coarse = ok;
  coarse.steps_per_contact = 30;
  refused(Materials<HertzMindlin>{{ok, coarse}}, "differ in steps_per_contact (100 and 30)");
  Materials<HertzMindlin> pair{{ok}};
  pair.set_pair(0, 2, ok);
  refused(pair, "set_pair(0, 2) names no material");
  pair = Materials<HertzMindlin>{{ok, ok}};
  pair.set_pair(0, 1, bad);
  refused(pair, "materials 0 and 1: grains::contact::Hertz: poisson_ratio");

  // A body's material must exist, when it is set and again at initialize().
  S sim(Materials<HertzMindlin>{{ok, ok}}, box);
  sim.add_particle(CollisionSphere{1e-6, 2500.0}, {5e-6, 5e-6, 5e-6});
  REQUIRE_THROWS_WITH(sim.set_material(0, 2),
                      grains_test::contains("material 2 does not exist: the contact law has 2"));
  REQUIRE_THROWS_AS(sim.set_material(1, 0), std::out_of_range);
  sim.set_material(0, 1);
  sim.policy<Materials<HertzMindlin>>().materials.pop_back();
  sim.set_time_step(1e-10);
  REQUIRE_THROWS_WITH(
      sim.initialize(),
      grains_test::contains("particle 0 has material 1, but the contact law has 1"));
}

TEST_CASE("ContactModel compositions mix part by part", "[contact][materials]") {
  using Law = ContactModel<contact::Hooke, contact::Undamped>;
  Materials<Law> law{{Law{{1e3}, {}}, Law{{3e3}, {}}}};
  const double rho = 1000.0, r = 1e-3, v = 0.01;
  CollisionSetup s{
      .radius1 = r, .radius2 = r, .density = rho, .speed = v, .material1 = 0, .material2 = 1};
  const auto out = contact::simulate_collision(law, s);
  const double m = rho * 4.0 / 3.0 * M_PI * r * r * r, ms = 0.5 * m;
  // The linear spring's half period pi sqrt(m*/k), k = 1.5e3 N/m (the springs in series).
  REQUIRE(relative(out.contact_duration, M_PI * std::sqrt(ms / 1.5e3)) < 0.005);
  REQUIRE(std::abs(out.restitution_normal - 1.0) < 2e-3);
}

}  // namespace file_test_materials
