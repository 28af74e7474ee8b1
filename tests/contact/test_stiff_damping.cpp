// The paper's stiff damping (Eq. 5 with gamma_n = 5e-4 s, ~1e4 contact times) integrated
// implicitly (HertzMindlin::stiff_damping; passes/stiff_damping.hpp), against analytic answers:
// the over-damped creep of a pressed pair, exp(-2t / (3 gamma_n)); an impact stopped without
// rebound; a column of spheres at the static Hertz overlaps; two step sizes; the energy balance;
// agreement with the explicit scheme where that one is stable.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <grains/boundary/box_walls.hpp>
#include <grains/boundary/gravity.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/contact/implicit_damping.hpp>
#include <grains/drivers/collision.hpp>
#include <grains/engine/scene_checkpoint.hpp>
#include <grains/rotation/implicit_quaternion_leapfrog.hpp>
#include <grains/simulation.hpp>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include "grains_test.hpp"
#include "step/fingerprint.hpp"
#include "step/particles.hpp"
#include "step/pile.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_stiff_damping {

using namespace grains;
using contact::CollisionSphere;

namespace {
constexpr double radius = 1e-5, density = 1672.91, gamma_paper = 5e-4;
HertzMindlin paper_stiff(bool clamp) {
  return HertzMindlin{.young_modulus = 1e8,
                      .poisson_ratio = 0.3,
                      .friction = 0.0,
                      .gamma_n = gamma_paper,
                      .clamp_normal_force = clamp,
                      .stiff_damping = true};
}
double mass() { return density * 4.0 / 3.0 * M_PI * radius * radius * radius; }
double effective_modulus() { return 1e8 / (2 * (1 - 0.09)); }
}  // namespace

TEST_CASE(
    "stiff damping: a scene without grains::ImplicitDamping refuses a stiff law at "
    "initialize(), naming the policy",
    "[contact][stiff]") {
  Simulation<CollisionSphere, HertzMindlin> sim(paper_stiff(true));  // compiles no implicit solve
  sim.add_particle(CollisionSphere{radius, density}, {0, 0, 0});
  sim.add_particle(CollisionSphere{radius, density}, {3 * radius, 0, 0});
  sim.set_time_step(1e-9);
  REQUIRE_THROWS_WITH(sim.initialize(), grains_test::contains("add grains::ImplicitDamping"));
  HertzMindlin explicit_law = paper_stiff(true);  // the same law explicit: accepted
  explicit_law.stiff_damping = false;
  sim.policy<HertzMindlin>() = explicit_law;
  sim.set_time_step(sim.time_step_limit().max_dt);
  REQUIRE_NOTHROW(sim.initialize());
}

TEST_CASE("stiff damping: a pressed pair creeps apart as exp(-2t / (3 gamma_n)), at two step sizes",
          "[contact][stiff]") {
  // Over-damped (m*/c ~ 1e-9 s << gamma_n): F_el + c d' = 0, 4/3 E* sqrt(R*) d^{3/2} = -2 gamma_n
  // E* sqrt(R* d) d', so d = d0 exp(-2t / (3 gamma_n)) (unclamped: slowing the creep down takes a
  // small net pull; clamped, the pair cannot decelerate and coasts apart at the creep speed it
  // reached, the impact case below).
  std::vector<double> rates, balance;
  for (const double scale : {1.0, 0.5}) {
    using S = Simulation<CollisionSphere, HertzMindlin, ImplicitDamping>;
    S sim(paper_stiff(false));
    const double d0 = 1e-3 * radius;
    sim.add_particle(CollisionSphere{radius, density}, {0, 0, 0});
    sim.add_particle(CollisionSphere{radius, density}, {2 * radius - d0, 0, 0});
    sim.accept_initial_overlaps(true);
    sim.set_expected_impact_speed(1e-3);
    const TimeStepLimit limit = sim.time_step_limit();
    INFO("limit " << limit.term << " " << limit.max_dt);
    sim.set_time_step(scale * limit.max_dt);
    sim.initialize();
    const double e0 = sim.energy().total();
    const double t_end = 1.5 * gamma_paper;  // d falls to exp(-1)
    const auto steps = static_cast<std::size_t>(t_end / sim.time_step());
    double worst = 0.0;
    double dissipated = 0.0;
    for (std::size_t k = 0; k < steps; k += steps / 10) {
      for (std::size_t q = 0; q < steps / 10; ++q) {  // the damping work of every step is >= 0
        sim.step();
        REQUIRE(sim.energy().dissipated_damping >= dissipated);
        dissipated = sim.energy().dissipated_damping;
      }
      const double d = 2 * radius - (sim.bodies().position(1) - sim.bodies().position(0)).norm();
      const double expected = d0 * std::exp(-2 * sim.time() / (3 * gamma_paper));
      worst = std::max(worst, std::abs(d - expected) / expected);
    }
    const double d = 2 * radius - (sim.bodies().position(1) - sim.bodies().position(0)).norm();
    rates.push_back(std::log(d0 / d) / sim.time());
    INFO("dt " << sim.time_step() << ", worst relative error " << worst << ", rate " << rates.back()
               << " (analytic " << 2 / (3 * gamma_paper) << ")");
    REQUIRE(worst < 0.01);
    // The damping work is what the elastic energy lost: the balance closes to the velocity
    // Verlet's error at whole steps, O((w dt)^2) with w = sqrt(k_n / m*) (the velocity at whole
    // steps carries half an elastic kick, F dt / 2m, that the damping takes back in the drift).
    const auto e = sim.energy();
    INFO("E_total " << e.total() << " at the start " << e0 << ", dissipated "
                    << e.dissipated_damping);
    REQUIRE(e.dissipated_damping > 0.5 * e0);
    balance.push_back(std::abs(e.total() - e0) / e0);
  }
  INFO("balance " << balance[0] << " at dt, " << balance[1] << " at dt / 2");
  REQUIRE(std::abs(rates[0] - rates[1]) < 1e-3 * rates[1]);
  REQUIRE(balance[0] < 0.02);
  REQUIRE(balance[1] < 0.3 * balance[0]);
}

TEST_CASE(
    "stiff damping: a column of five spheres settles at each contact's static Hertz overlap, "
    "without "
    "overshoot, at two step sizes",
    "[contact][stiff][walls][slow]") {
  // Contact j from the floor carries (5 - j) m g: the floor F = 5 m g with R* = r, the pair j
  // (spheres j - 1 and j) F = (5 - j) m g with R* = r/2; at rest 4/3 E* sqrt(R*) d^{3/2} = F.
  // Over-damped: each contact a Kelvin-Voigt element with c = gamma_n k_n, so the column relaxes
  // with the one time gamma_n (linearised), 14 gamma_n to 1e-6.
  const double g = 1e3;
  std::vector<double> expected(5);
  expected[0] =
      std::pow(3 * 5 * mass() * g / (4 * effective_modulus() * std::sqrt(radius)), 2.0 / 3.0);
  for (int j = 1; j < 5; ++j)
    expected[j] = std::pow(
        3 * (5 - j) * mass() * g / (4 * effective_modulus() * std::sqrt(0.5 * radius)), 2.0 / 3.0);
  std::vector<std::vector<double>> found;
  for (const double scale : {1.0, 0.5}) {
    for (const bool clamp : {true, false}) {
      if (scale < 1.0 && !clamp)
        continue;  // the readings agree at rest (no pull); one of them at dt / 2
      using S = Simulation<CollisionSphere, HertzMindlin, ImplicitDamping, BoxWalls, Gravity>;
      S sim(paper_stiff(clamp),
            BoxWalls{.lower = {-5 * radius, -5 * radius, 0},
                     .upper = {5 * radius, 5 * radius, 20 * radius}},
            Gravity{{0, 0, -g}});
      for (int j = 0; j < 5; ++j)  // touching, a rounding apart
        sim.add_particle(CollisionSphere{radius, density},
                         {0, 0, (2 * j + 1) * radius * (1 + 1e-9)});
      sim.set_expected_impact_speed(1e-3);
      sim.set_time_step(scale * sim.time_step_limit().max_dt);
      sim.initialize();
      const auto& B = sim.bodies();
      auto overlaps = [&] {
        std::vector<double> d(5);
        d[0] = radius - B.z[0];
        for (int j = 1; j < 5; ++j) d[j] = 2 * radius - (B.z[j] - B.z[j - 1]);
        return d;
      };
      const auto steps = static_cast<std::size_t>(16 * gamma_paper / sim.time_step());
      double overshoot = 0.0;
      for (std::size_t k = 0; k < steps; k += 100) {
        sim.run(100);
        const auto d = overlaps();
        for (int j = 0; j < 5; ++j) overshoot = std::max(overshoot, d[j] / expected[j] - 1.0);
      }
      const auto d = overlaps();
      INFO("dt " << sim.time_step() << (clamp ? " clamped" : " as printed") << ": floor " << d[0]
                 << " (" << expected[0] << "), top pair " << d[4] << " (" << expected[4]
                 << "), largest overshoot " << overshoot);
      for (int j = 0; j < 5; ++j) REQUIRE(std::abs(d[j] - expected[j]) < 1e-6 * expected[j]);
      REQUIRE(overshoot < 1e-6);
      found.push_back(d);
    }
  }
  for (std::size_t r = 1; r < found.size(); ++r)
    for (int j = 0; j < 5; ++j) REQUIRE(std::abs(found[r][j] - found[0][j]) < 2e-6 * expected[j]);
}

TEST_CASE("stiff damping: an impact with the paper's gamma_n stops without rebound",
          "[contact][stiff]") {
  // Clamped or as printed, the approach is stopped within the contact's first steps and the pair
  // then creeps apart at the over-damped speed (2/3) d / gamma_n, below 1e-5 of the approach speed
  // (as printed it slows down with d; clamped it keeps that speed, the deceleration needing a pull,
  // and the contact ends after about 1.5 gamma_n).
  for (const bool clamp : {true, false}) {
    using S = Simulation<CollisionSphere, HertzMindlin, ImplicitDamping>;
    S sim(paper_stiff(clamp));
    const double v = 0.02;
    sim.add_particle(CollisionSphere{radius, density}, {0, 0, 0}, Eigen::Quaterniond::Identity(),
                     {0.5 * v, 0, 0});
    sim.add_particle(CollisionSphere{radius, density}, {2.001 * radius, 0, 0},
                     Eigen::Quaterniond::Identity(), {-0.5 * v, 0, 0});
    sim.set_expected_impact_speed(v);
    sim.set_time_step(sim.time_step_limit().max_dt);
    sim.initialize();
    const double e0 = sim.energy().total(), k0 = sim.energy().kinetic();
    const auto& B = sim.bodies();
    const auto steps = static_cast<std::size_t>(gamma_paper / sim.time_step());
    double deepest = 0.0, fastest_out = 0.0, d_prev = 0.0;
    bool touched = false;
    for (std::size_t k = 0; k < steps; ++k) {
      sim.step();
      // The separation speed from the positions (in the over-damped regime the velocities at whole
      // steps carry half an elastic kick the damping takes back in the next drift).
      const double d = 2 * radius - (B.position(1) - B.position(0)).norm();
      if (touched && d < deepest)
        fastest_out = std::max(fastest_out, (d_prev - d) / sim.time_step());
      touched = touched || d > 0.0;
      deepest = std::max(deepest, d);
      d_prev = d;
    }
    const auto e = sim.energy();
    INFO((clamp ? "clamped" : "as printed")
         << ": deepest " << deepest << " m, fastest separation " << fastest_out << " m/s, kinetic "
         << e.kinetic() << " of " << k0 << ", balance " << (e.total() - e0) / k0);
    REQUIRE(touched);
    REQUIRE(fastest_out > 0.0);  // it does creep apart, at the over-damped speed (2/3) d / gamma_n
    REQUIRE(std::abs(fastest_out - 2.0 / 3.0 * deepest / gamma_paper) < 0.05 * fastest_out);
    REQUIRE(fastest_out < 1e-5 * v);
    REQUIRE(e.dissipated_damping > 0.999 * k0);
    REQUIRE(std::abs(e.total() - e0) < 1e-3 * k0);
    REQUIRE(sim.contact_count() == 1);  // still in contact, creeping out
  }
}

TEST_CASE("stiff damping with a weak gamma_n agrees with the explicit scheme", "[contact][stiff]") {
  // Where the explicit scheme is stable and accurate (gamma_n = 1e-9 s on the paper's 0.1 um
  // spheres: e = 0.708, within 4e-5 of RK4), the implicit impulse gives the same restitution to
  // the first order of its splitting.
  HertzMindlin explicit_law{.young_modulus = 1e8,
                            .poisson_ratio = 0.3,
                            .friction = 0.0,
                            .gamma_n = 1e-9,
                            .steps_per_contact = 200};
  HertzMindlin stiff = explicit_law;
  stiff.stiff_damping = true;
  contact::CollisionSetup s{.radius1 = 1e-7, .radius2 = 1e-7, .density = density, .speed = 0.02};
  const auto a = contact::simulate_collision(explicit_law, s);
  s.dt = a.dt;  // the same step (the stiff law drops the damping limit)
  const auto b = contact::simulate_collision(stiff, s);
  INFO("explicit e = " << a.restitution_normal << ", implicit " << b.restitution_normal << ", dt "
                       << a.dt);
  // Measured 2.5e-4 apart (relative) at this step; the splitting converges slowly (collision --dt:
  // 1.8e-4, 7.9e-5, 3.7e-5 absolute at dt, dt/2, dt/4); twice the measured is the bound.
  REQUIRE(std::abs(b.restitution_normal - a.restitution_normal) < 5e-4 * a.restitution_normal);
  REQUIRE(std::abs(b.energy_error) < 1e-3);
}

namespace {
using FloorScene = Simulation<test::PaperTriplet, HertzMindlin, ImplicitDamping,
                              ImplicitQuaternionLeapfrog, BoxWalls, Gravity>;
/// The paper's triplet tilted so that its three spheres touch the floor (sin theta = (b - a) /
/// (y_b - y_a) about its x axis), a hair above it, moving at v and w [m/s, rad/s], in a 2 um box
/// under gravity g [m/s^2], at the largest step the law allows for impacts at impact_speed [m/s].
FloorScene triplet_on_its_feet(const HertzMindlin& law, double g, const Eigen::Vector3d& v,
                               const Eigen::Vector3d& w, double impact_speed) {
  using test::PaperTriplet;
  FloorScene sim(law, ImplicitQuaternionLeapfrog{},
                 BoxWalls{.lower = {-1e-6, -1e-6, 0}, .upper = {1e-6, 1e-6, 2e-6}},
                 Gravity{{0, 0, -g}});
  const PaperTriplet t;
  const auto s = t.body_spheres();
  const double sin_t = (PaperTriplet::b - PaperTriplet::a) / (s[0].center.y() - s[1].center.y());
  const Eigen::Quaterniond q(Eigen::AngleAxisd(std::asin(sin_t), Eigen::Vector3d::UnitX()));
  const double z = PaperTriplet::b - (q * s[0].center).z();
  sim.add_particle(t, {0, 0, z * (1 + 1e-9)}, q, v, w);
  sim.set_expected_impact_speed(impact_speed);
  sim.set_time_step(sim.time_step_limit().max_dt);
  return sim;
}
}  // namespace

TEST_CASE(
    "stiff damping: the paper's triplet comes to rest on the floor at the static Hertz overlaps of "
    "its "
    "three feet",
    "[contact][stiff][walls][rotation]") {
  // The Sigma2v triplet (test::PaperTriplet) tilted so that its three spheres touch the floor
  // (sin theta = (b - a) / (y_b - y_a) about its x axis), dropped from rest under g = 1e5 m/s^2.
  // At rest each foot k carries F_k from the statics of the body (sum F_k = m g, sum F_k (x_k - X)
  // = sum F_k (y_k - Y) = 0 over the feet below the sphere centres), and 4/3 E* sqrt(r_k) d_k^{3/2}
  // = F_k. gamma_n = 5e-6 s (c dt / m* ~ 20, far past the explicit limit; the literal 5e-4 s would
  // need 16 gamma_n = 8e6 steps here): the rotation scheme takes the impulses' torques.
  HertzMindlin law = paper_stiff(true);
  law.gamma_n = 5e-6;
  const double g = 1e5;
  FloorScene sim =
      triplet_on_its_feet(law, g, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 1e-3);
  const test::PaperTriplet t;
  sim.initialize();
  sim.run(static_cast<std::size_t>(16 * law.gamma_n.value() / sim.time_step()));
  const auto& S3 = sim.spheres();
  const Eigen::Vector3d X = sim.bodies().position(0);
  Eigen::Matrix3d A;
  for (int k = 0; k < 3; ++k) A.col(k) = Eigen::Vector3d(1.0, S3.x[k] - X.x(), S3.y[k] - X.y());
  const Eigen::Vector3d F = A.fullPivLu().solve(Eigen::Vector3d(t.mass() * g, 0, 0));
  REQUIRE(sim.wall_contact_count() == 3);
  for (int k = 0; k < 3; ++k) {
    const double r = S3.radius[k], d = r - S3.z[k];
    const double expected =
        std::pow(3 * F[k] / (4 * effective_modulus() * std::sqrt(r)), 2.0 / 3.0);
    INFO("foot " << k << ": load " << F[k] << " N, overlap " << d << " (static " << expected
                 << ")");
    REQUIRE(F[k] > 0.0);
    REQUIRE(std::abs(d - expected) < 1e-5 * expected);
  }
}

TEST_CASE(
    "stiff damping: a spinning triplet landing with friction loses its spin (friction stays stable "
    "beside the implicit normal damping)",
    "[contact][stiff][walls][rotation]") {
  // The triplet on its three feet, as above, with the literal gamma_n, friction 0.3, spinning at
  // 2e4 rad/s about the vertical and sliding at 1 mm/s. Friction (explicit) and the implicit
  // normal impulses couple through the body's rotation: at a foot the effective mass is
  // m / (1 + m (r x t)^2 / I), about m/3.7 here. With the tangential damping capped at m*/dt and
  // the unclamped reading's Coulomb limit from the last step's total normal force, the spin blew
  // up (16.5 m/s at step 364, measured); either of today's rules (cap damping_resolution m*/dt;
  // unclamped limit from F_el) alone passes (docs/contacts.md, "Stiff damping"). Friction and
  // damping only take energy away, so the spin must never exceed its start, in either reading of
  // Eq. 5, and must end far below it.
  for (const bool clamp : {true, false}) {
    INFO((clamp ? "clamped" : "as printed"));
    HertzMindlin law = paper_stiff(clamp);
    law.friction = 0.3;
    const double spin = 2e4;
    FloorScene sim = triplet_on_its_feet(law, 1e5, {1e-3, 0, 0}, {0, 0, spin}, 1e-2);
    sim.initialize();
    double largest = 0.0;
    for (int k = 0; k < 20000; ++k) {
      sim.step();
      largest = std::max(largest, sim.bodies().omega_world(0).norm());
    }
    INFO("largest spin " << largest << " rad/s, last " << sim.bodies().omega_world(0).norm());
    CHECK(sim.wall_contact_count() >= 1);
    CHECK(largest <= spin * (1 + 1e-6));
    CHECK(sim.bodies().omega_world(0).norm() < 0.5 * spin);
  }
}

TEST_CASE(
    "stiff damping: Eq. 7's Coulomb limit takes the elastic plus the last step's damping force "
    "where "
    "clamped (the elastic force alone with stiff_friction_elastic, and always as printed)",
    "[contact][stiff]") {
  // One sliding contact through the law's own kernel (HertzMindlin::force): a tangential
  // displacement far past Mindlin-Deresiewicz's s_max, so |F_t| = mu |F_n| for the F_n the limit
  // takes; the last step's damping force (kept in the history by the solve) is 3 F_el.
  const double d = 1e-9, r_star = 5e-8, m_star = 3.5e-18, dt = 5e-10;
  const double f_el = 4.0 / 3.0 * effective_modulus() * std::sqrt(r_star) * std::pow(d, 1.5);
  for (const bool clamp : {true, false})
    for (const bool elastic : {false, true}) {
      INFO("clamped " << clamp << ", stiff_friction_elastic " << elastic);
      HertzMindlin law = paper_stiff(clamp);
      law.friction = 0.3;
      law.stiff_friction_elastic = elastic;
      HertzMindlin::History h{};
      h.started = 1.0;
      h.damping = 3.0 * f_el;
      h.dtx = 1e-6;  // [m], s_max here is ~1e-10 m
      const ContactPoint p{Eigen::Vector3d::UnitZ(), d, r_star, m_star,
                           Eigen::Vector3d(1e-3, 0, 0)};
      const ContactForce f = law.force(p, h, dt);
      CHECK(f.force.z() == Approx(f_el).epsilon(
                               1e-12));  // the normal force is elastic: the solve adds the damping
      const double tangential = std::hypot(f.force.x(), f.force.y());
      CHECK(tangential == Approx(0.3 * (clamp && !elastic ? 4.0 : 1.0) * f_el).epsilon(1e-12));
    }
  HertzMindlin bad = paper_stiff(true);
  bad.stiff_damping = false;
  bad.stiff_friction_elastic = true;
  REQUIRE_THROWS_WITH(bad.validate(),
                      grains_test::contains("stiff_friction_elastic chooses the Coulomb limit"));
}

namespace {
// A random contact network for the solve alone (detail::StiffDamping): bodies of micrometre scale
// (m ~ 1e-11 kg, I ~ 1e-21 kg m^2, anisotropic, turned at random), sphere pairs and wall contacts,
// c dt / m ~ 1e4 (the paper's damping), more contacts than the bodies have degrees of freedom
// where `redundant`.
struct Network {
  std::vector<Eigen::Vector3d> v, w;
  std::vector<double> inv_mass;
  std::vector<Eigen::Matrix3d> inv_inertia;
  std::vector<detail::StiffDamping::Contact> contacts;
  double dt = 1e-8;
};

/// One body of random mass (1e-11 kg x 0.5 ... 2), principal moments and axes, v* and w*.
void add_random_body(Network& net, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.5, 2.0);
  const double m = 1e-11 * pos(rng);
  net.inv_mass.push_back(1.0 / m);
  const Eigen::Vector3d moments = m * 1e-10 * Eigen::Vector3d(pos(rng), pos(rng), pos(rng));
  const Eigen::Matrix3d R =
      Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
  net.inv_inertia.push_back(R * moments.cwiseInverse().asDiagonal() * R.transpose());
  net.v.push_back(1e-3 * Eigen::Vector3d(u(rng), u(rng), u(rng)));
  net.w.push_back(1e2 * Eigen::Vector3d(u(rng), u(rng), u(rng)));
}

Network random_network(std::uint64_t seed, std::size_t bodies, std::size_t contacts) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.5, 2.0);
  auto unit = [&] {
    Eigen::Vector3d x(u(rng), u(rng), u(rng));
    return Eigen::Vector3d(x.normalized());
  };
  Network net;
  for (std::size_t b = 0; b < bodies; ++b) {
    add_random_body(net, rng);
  }
  std::uniform_int_distribution<std::uint32_t> body(0, static_cast<std::uint32_t>(bodies - 1));
  for (std::size_t k = 0; k < contacts; ++k) {
    const std::uint32_t i = body(rng);
    std::uint32_t j = body(rng);
    if (k % 5 == 0)
      j = detail::StiffDamping::no_body;  // a wall
    else if (j == i)
      j = (i + 1) % static_cast<std::uint32_t>(bodies);
    const double c = 10.0 * pos(rng);  // [kg/s]: c dt / m ~ 1e4
    net.contacts.push_back({i, j, unit(), 1e-5 * unit(), 1e-5 * unit(), c, 1e-7 * pos(rng),
                            k % 3 == 0 ? 0.0 : 1e-15 * u(rng)});
  }
  return net;
}

struct Solved {
  std::vector<double> lambda;
  std::vector<Eigen::Vector3d> v, w;
  StiffDampingReport report;
};

Solved solve_network(const Network& net, StiffDampingSolver settings, bool clamp, int threads = 1) {
  detail::StiffDamping sd;
  sd.settings = settings;
  for (const auto& c : net.contacts) sd.add(c);
  Solved s{{}, net.v, net.w, {}};
  sd.solve(
      s.v, s.w, net.v, net.w, net.inv_mass.data(),
      [&](std::uint32_t b) { return net.inv_inertia[b]; }, net.dt, clamp, threads, 1);
  for (std::size_t k = 0; k < sd.size(); ++k) s.lambda.push_back(sd.impulse(k));
  s.report = sd.report();
  return s;
}

// The system written out densely, independently of the solver, in plain loops (no Eigen
// products: GCC 12's AVX-512 intrinsics raise a false -Wmaybe-uninitialized in them, bug 105593):
// J (contacts x 6 per body), the block-diagonal M^-1, H = J M^-1 J^T + (C dt)^-1, u* = -J v*.
using Matrix = std::vector<std::vector<double>>;
struct Dense {
  Matrix J, Minv, H;
  std::vector<double> ustar, vstar;
};

Dense dense_system(const Network& net) {
  const std::size_t n = net.contacts.size(), nb = net.v.size(), m = 6 * nb;
  Dense d;
  d.J.assign(n, std::vector<double>(m, 0.0));
  d.Minv.assign(m, std::vector<double>(m, 0.0));
  d.vstar.assign(m, 0.0);
  for (std::size_t b = 0; b < nb; ++b)
    for (int r = 0; r < 3; ++r) {
      d.Minv[6 * b + r][6 * b + r] = net.inv_mass[b];
      for (int c = 0; c < 3; ++c) d.Minv[6 * b + 3 + r][6 * b + 3 + c] = net.inv_inertia[b](r, c);
      d.vstar[6 * b + r] = net.v[b](r);
      d.vstar[6 * b + 3 + r] = net.w[b](r);
    }
  for (std::size_t k = 0; k < n;
       ++k) {  // separation speed = (v_I + w_I x r_I - v_J - w_J x r_J) . n
    const auto& c = net.contacts[k];
    const Eigen::Vector3d ai = c.ri.cross(c.n), aj = c.rj.cross(c.n);
    for (int r = 0; r < 3; ++r) {
      d.J[k][6 * c.i + r] += c.n(r);
      d.J[k][6 * c.i + 3 + r] += ai(r);
      if (c.j != detail::StiffDamping::no_body) {
        d.J[k][6 * c.j + r] -= c.n(r);
        d.J[k][6 * c.j + 3 + r] -= aj(r);
      }
    }
  }
  Matrix JM(n, std::vector<double>(m, 0.0));  // J M^-1
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t a = 0; a < m; ++a)
      for (std::size_t q = 0; q < m; ++q) JM[k][q] += d.J[k][a] * d.Minv[a][q];
  d.H.assign(n, std::vector<double>(n, 0.0));
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t l = 0; l < n; ++l)
      for (std::size_t q = 0; q < m; ++q) d.H[k][l] += JM[k][q] * d.J[l][q];
  for (std::size_t k = 0; k < n; ++k) d.H[k][k] += 1.0 / (net.contacts[k].c * net.dt);
  d.ustar.assign(n, 0.0);
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t q = 0; q < m; ++q) d.ustar[k] -= d.J[k][q] * d.vstar[q];
  return d;
}

std::vector<double> times(const Matrix& A, const std::vector<double>& x) {
  std::vector<double> y(A.size(), 0.0);
  for (std::size_t r = 0; r < A.size(); ++r)
    for (std::size_t c = 0; c < x.size(); ++c) y[r] += A[r][c] * x[c];
  return y;
}

/// H x = b by Cholesky (H symmetric positive definite).
std::vector<double> cholesky_solve(const Matrix& H, const std::vector<double>& b) {
  const std::size_t n = H.size();
  Matrix L(n, std::vector<double>(n, 0.0));
  for (std::size_t j = 0; j < n; ++j) {
    double s = H[j][j];
    for (std::size_t k = 0; k < j; ++k) s -= L[j][k] * L[j][k];
    L[j][j] = std::sqrt(s);
    for (std::size_t i = j + 1; i < n; ++i) {
      double t = H[i][j];
      for (std::size_t k = 0; k < j; ++k) t -= L[i][k] * L[j][k];
      L[i][j] = t / L[j][j];
    }
  }
  std::vector<double> y(n), x(n);
  for (std::size_t i = 0; i < n; ++i) {
    double t = b[i];
    for (std::size_t k = 0; k < i; ++k) t -= L[i][k] * y[k];
    y[i] = t / L[i][i];
  }
  for (std::size_t i = n; i-- > 0;) {
    double t = y[i];
    for (std::size_t k = i + 1; k < n; ++k) t -= L[k][i] * x[k];
    x[i] = t / L[i][i];
  }
  return x;
}

double max_abs(const std::vector<double>& x) {
  double m = 0.0;
  for (double v : x) m = std::max(m, std::abs(v));
  return m;
}

/// The largest relative difference of a body's velocity or angular velocity from those of
/// impulses lambda through the dense system.
double velocity_error(const Network& net, const Solved& s, const std::vector<double>& lambda,
                      const Dense& d) {
  std::vector<double> jl(d.vstar.size(), 0.0);  // J^T lambda
  for (std::size_t k = 0; k < lambda.size(); ++k)
    for (std::size_t q = 0; q < jl.size(); ++q) jl[q] += d.J[k][q] * lambda[k];
  std::vector<double> v = times(d.Minv, jl);
  for (std::size_t q = 0; q < v.size(); ++q) v[q] += d.vstar[q];
  double worst = 0.0;
  for (std::size_t b = 0; b < net.v.size(); ++b) {
    const Eigen::Vector3d lin(v[6 * b], v[6 * b + 1], v[6 * b + 2]),
        ang(v[6 * b + 3], v[6 * b + 4], v[6 * b + 5]);
    worst =
        std::max({worst, (s.v[b] - lin).norm() / lin.norm(), (s.w[b] - ang).norm() / ang.norm()});
  }
  return worst;
}
}  // namespace

TEST_CASE(
    "stiff damping's solve: every method (Gauss-Seidel also over- and under-relaxed; conjugate "
    "gradients unclamped) reaches the dense backward-Euler solution of a redundant network",
    "[contact][stiff]") {
  using Method = StiffDampingSolver::Method;
  for (const std::size_t contacts :
       {std::size_t{20},
        std::size_t{40}}) {  // 60 degrees of freedom (a bed: ~3 contacts per triplet)
    const Network net = random_network(7 + contacts, 10, contacts);
    const Dense d = dense_system(net);
    INFO(contacts << " contacts");
    // Unclamped: H lambda = u*, solved densely (Cholesky).
    const std::vector<double> exact = cholesky_solve(d.H, d.ustar);
    {
      std::vector<double> r = times(d.H, exact);
      for (std::size_t k = 0; k < contacts; ++k) r[k] -= d.ustar[k];
      REQUIRE(max_abs(r) <= 1e-9 * max_abs(d.ustar));
    }
    // The accelerated gradient; Gauss-Seidel plain, over-relaxed after 8 sweeps (the default) and
    // from the first, and under-relaxed.
    const std::vector<StiffDampingSolver> solvers = {
        {.method = Method::accelerated_gradient, .tolerance = 1e-12},
        {.method = Method::gauss_seidel, .tolerance = 1e-12, .relaxation = 1.0},
        {.method = Method::gauss_seidel, .tolerance = 1e-12},
        {.method = Method::gauss_seidel,
         .tolerance = 1e-12,
         .relaxation = 1.9,
         .relaxation_from = 0},
        {.method = Method::gauss_seidel,
         .tolerance = 1e-12,
         .relaxation = 0.6,
         .relaxation_from = 0}};
    std::vector<StiffDampingSolver> unclamped = solvers;  // conjugate gradients: as printed only
    unclamped.push_back({.method = Method::conjugate_gradient, .tolerance = 1e-12});
    unclamped.push_back({.method = Method::gauss_seidel_conjugate_gradient, .tolerance = 1e-12});
    unclamped.push_back({.method = Method::automatic, .tolerance = 1e-12});
    for (const StiffDampingSolver& solver : unclamped) {
      INFO("method " << static_cast<int>(solver.method) << ", relaxation " << solver.relaxation
                     << " from sweep " << solver.relaxation_from);
      const Solved s = solve_network(net, solver, false);
      CHECK(s.report.last_residual <= 1e-12);
      CHECK(s.report.solves == 1);
      CHECK(s.report.last_contacts == contacts);
      // The velocities (what the bodies move with) to the tolerance; the impulses less tightly
      // where contacts outnumber degrees of freedom (combinations that move no body are set by
      // the weak 1/(c dt) alone).
      CHECK(velocity_error(net, s, exact, d) <= 1e-8);
      double worst = 0.0;
      for (std::size_t k = 0; k < contacts; ++k)
        worst = std::max(worst, std::abs(s.lambda[k] - exact[k]));
      CHECK(worst <= 1e-6 * max_abs(exact));
    }
    // Clamped: the KKT conditions of the bound-constrained problem, checked with the dense H.
    for (const StiffDampingSolver& solver : solvers) {
      INFO("clamped, method " << static_cast<int>(solver.method) << ", relaxation "
                              << solver.relaxation << " from sweep " << solver.relaxation_from);
      const Solved s = solve_network(net, solver, true);
      std::vector<double> g = times(d.H, s.lambda);
      for (std::size_t k = 0; k < contacts; ++k) g[k] -= d.ustar[k];
      std::size_t at_bound = 0;
      double scale = 0.0;
      for (std::size_t k = 0; k < contacts; ++k)
        scale = std::max({scale, std::abs(s.lambda[k]), net.contacts[k].elastic * net.dt});
      for (std::size_t k = 0; k < contacts; ++k) {
        const double x = s.lambda[k], lower = -net.contacts[k].elastic * net.dt;
        REQUIRE(x >= lower);
        const double natural = x - std::max(lower, x - g[k] / d.H[k][k]);
        CHECK(std::abs(natural) <= 1e-11 * scale);
        if (x == lower) ++at_bound;
      }
      CHECK(at_bound > 0);  // the clamp is active somewhere, so the bound is tested
      CHECK(at_bound < contacts);
    }
    // Conjugate gradients have no bounds to keep: refused with the clamp, naming the remedy.
    for (const Method method :
         {Method::conjugate_gradient, Method::gauss_seidel_conjugate_gradient})
      REQUIRE_THROWS_WITH(solve_network(net, {.method = method}, true),
                          grains_test::contains("solves Eq. 5 as printed only") &&
                              grains_test::contains("use gauss_seidel or accelerated_gradient"));
    // The default (automatic) is Gauss-Seidel with the clamp and the Gauss-Seidel-preconditioned
    // conjugate gradients as printed, to the bit.
    const auto same = [](const Solved& a, const Solved& b) {
      CHECK(a.lambda == b.lambda);
      CHECK(a.v == b.v);
      CHECK(a.w == b.w);
      CHECK(a.report.iterations == b.report.iterations);
    };
    same(solve_network(net, {}, true), solve_network(net, {.method = Method::gauss_seidel}, true));
    same(solve_network(net, {}, false),
         solve_network(net, {.method = Method::gauss_seidel_conjugate_gradient}, false));
    // The two methods agree with each other at the default tolerance too.
    const Solved a = solve_network(net, {.method = Method::accelerated_gradient}, true),
                 b = solve_network(net, {}, true);
    CHECK(velocity_error(net, a, b.lambda, d) <= 1e-5);
  }
}

TEST_CASE(
    "stiff damping's solve: Gauss-Seidel and conjugate gradients give the same bits on 1 to 4 "
    "threads, and "
    "each other's velocities",
    "[contact][stiff]") {
  using Method = StiffDampingSolver::Method;
  const auto same_bits = [](const Solved& a, const Solved& b) {
    CHECK(a.report.last_iterations == b.report.last_iterations);
    CHECK(a.lambda == b.lambda);  // bit for bit
    CHECK(a.v == b.v);
    CHECK(a.w == b.w);
  };
  const auto max_velocity_gap = [](const Solved& a, const Solved& b) {
    double gap = 0.0, top = 0.0;
    for (std::size_t k = 0; k < a.v.size(); ++k) {
      gap = std::max(gap, (a.v[k] - b.v[k]).norm());
      top = std::max(top, b.v[k].norm());
    }
    return gap / top;
  };
  // 1500 contacts on 400 bodies: six blocks of conjugate gradients' dot products, so every team of
  // up to 4 splits them. (Gauss-Seidel runs on one thread whatever the team: checked alike.)
  const StiffDampingSolver cg{.method = Method::conjugate_gradient, .tolerance = 1e-12},
      gs{.method = Method::gauss_seidel, .tolerance = 1e-12},
      gscg{.method = Method::gauss_seidel_conjugate_gradient, .tolerance = 1e-12};
  {
    const Network net = random_network(11, 400, 1500);
    const Solved cg1 = solve_network(net, cg, false, 1), gs1 = solve_network(net, gs, false, 1),
                 clamped1 = solve_network(net, gs, true, 1),
                 gscg1 = solve_network(net, gscg, false, 1);
    CHECK(cg1.report.last_residual <= 1e-12);
    CHECK(gs1.report.last_residual <= 1e-12);
    CHECK(gscg1.report.last_residual <= 1e-12);
    CHECK(cg1.report.last_iterations > 1);
    for (const int threads : {2, 3, 4}) {
      INFO(threads << " threads");
      same_bits(solve_network(net, cg, false, threads), cg1);
      same_bits(solve_network(net, gs, false, threads), gs1);
      same_bits(solve_network(net, gs, true, threads), clamped1);
      same_bits(solve_network(net, gscg, false, threads), gscg1);
    }
    // The methods' velocities agree (each its own order and sums).
    CHECK(max_velocity_gap(cg1, gs1) <= 1e-8);
    CHECK(max_velocity_gap(cg1, gscg1) <= 1e-8);
    // The symmetric Gauss-Seidel preconditioner takes fewer iterations than Jacobi's.
    INFO("Gauss-Seidel-preconditioned " << gscg1.report.last_iterations << " iterations, Jacobi "
                                        << cg1.report.last_iterations);
    CHECK(gscg1.report.last_iterations < cg1.report.last_iterations);
    // A solve that runs out of iterations on a team is the same error as on one thread.
    for (const Method method : {Method::conjugate_gradient, Method::gauss_seidel,
                                Method::gauss_seidel_conjugate_gradient})
      REQUIRE_THROWS_WITH(
          solve_network(net, {.method = method, .tolerance = 1e-12, .max_iterations = 2}, false, 3),
          grains_test::contains("did not converge in 2 iterations"));
  }
  // A hub: body 0 in 80 of 160 rows, more than Gauss-Seidel's 64 colours, so its last group (rows
  // for which no colour is free, visited in order on one thread) is in use. Heavy, as a body with
  // that many contacts is (a light hub couples its rows so strongly that Gauss-Seidel needs ~6e4
  // sweeps at 1e-6; docs/contacts.md).
  {
    Network net = random_network(13, 40, 160);
    for (std::size_t k = 0; k < net.contacts.size(); k += 2)
      if (net.contacts[k].j != 0)
        net.contacts[k].i = 0;
      else
        net.contacts[k].j = detail::StiffDamping::no_body;  // 0 against a wall instead
    net.inv_mass[0] *= 1e-3;
    net.inv_inertia[0] *= 1e-3;
    const Dense d = dense_system(net);
    const std::vector<double> exact = cholesky_solve(d.H, d.ustar);
    const Solved gs1 = solve_network(net, gs, false, 1), clamped1 = solve_network(net, gs, true, 1),
                 gscg1 = solve_network(net, gscg, false, 1);
    CHECK(velocity_error(net, gs1, exact, d) <= 1e-8);
    CHECK(velocity_error(net, gscg1, exact, d) <= 1e-8);
    for (const int threads : {2, 3}) {
      INFO(threads << " threads");
      same_bits(solve_network(net, gs, false, threads), gs1);
      same_bits(solve_network(net, gs, true, threads), clamped1);
      same_bits(solve_network(net, gscg, false, threads), gscg1);
    }
  }
}

TEST_CASE(
    "stiff damping's solve: a network that does not converge in the cap is an error naming the "
    "residual",
    "[contact][stiff]") {
  const Network net = random_network(3, 10, 40);
  REQUIRE_THROWS_WITH(solve_network(net, {.tolerance = 1e-12, .max_iterations = 3}, true),
                      grains_test::contains("did not converge in 3 iterations") &&
                          grains_test::contains("raise StiffDampingSolver::max_iterations"));
  using S = Simulation<CollisionSphere, HertzMindlin, ImplicitDamping>;
  S sim(paper_stiff(true));
  for (const double bad : {0.0, 1.0, -1e-8, std::nan("")})
    REQUIRE_THROWS_WITH(sim.set_stiff_damping_solver({.tolerance = bad}),
                        grains_test::contains("tolerance"));
  REQUIRE_THROWS_WITH(sim.set_stiff_damping_solver({.max_iterations = 0}),
                      grains_test::contains("max_iterations"));
  for (const double bad : {0.0, 2.0, -0.5, std::nan("")})
    REQUIRE_THROWS_WITH(sim.set_stiff_damping_solver({.relaxation = bad}),
                        grains_test::contains("relaxation"));
  // Conjugate gradients keep no bounds: refused where the law clamps, when set and, for a law
  // clamped after it was set, by initialize() before any work; accepted as printed.
  using Method = StiffDampingSolver::Method;
  REQUIRE_THROWS_WITH(sim.set_stiff_damping_solver({.method = Method::conjugate_gradient}),
                      grains_test::contains("solves Eq. 5 as printed only"));
  REQUIRE_THROWS_WITH(
      sim.set_stiff_damping_solver({.method = Method::multilevel_conjugate_gradient}),
      grains_test::contains("multilevel_conjugate_gradient solves Eq. 5 as printed only") &&
          grains_test::contains("use gauss_seidel or accelerated_gradient"));
  S printed(paper_stiff(false));
  printed.set_stiff_damping_solver({.method = Method::conjugate_gradient});
  printed.add_particle(CollisionSphere{radius, density}, {0, 0, 0});
  printed.add_particle(CollisionSphere{radius, density}, {2 * radius - 1e-3 * radius, 0, 0});
  printed.accept_initial_overlaps(true);
  printed.set_expected_impact_speed(1e-3);
  printed.set_time_step(printed.time_step_limit().max_dt);
  printed.policy<HertzMindlin>().clamp_normal_force = true;
  REQUIRE_THROWS_WITH(printed.initialize(), grains_test::contains("solves Eq. 5 as printed only"));
  printed.policy<HertzMindlin>().clamp_normal_force = false;
  printed.initialize();
  printed.run(10);
  CHECK(printed.stiff_damping_report().solves == 11);
}

TEST_CASE(
    "stiff damping's solve: a contact without a dashpot (c = 0, the touch test's zero overlap) "
    "takes no "
    "impulse and leaves the rest as the network without it, in every method",
    "[contact][stiff]") {
  // The touch test counts a pair at d^2 < (r_a + r_b)^2 where the overlap r_a + r_b - d can round
  // to exactly 0; there Hertz's force and stiffness, and so c, are 0, and the row's 1/(c dt) is
  // infinite. Such contacts (a sphere pair with a warm start, a wall, a plain pair) must take
  // impulse 0 and change nothing else: the same bits as the network that lacks them.
  using Method = StiffDampingSolver::Method;
  const Network full = random_network(99, 10, 30);
  Network with_zero = full, without = full;
  without.contacts.clear();
  for (std::size_t k = 0; k < full.contacts.size(); ++k) {
    const bool zero = k == 4 || k == 10 || k == 18;  // 10: a wall (k % 5 == 0); 4, 10: warm starts
    if (zero) {
      with_zero.contacts[k].c = 0.0;
      with_zero.contacts[k].elastic = 0.0;
    } else {
      without.contacts.push_back(full.contacts[k]);
    }
  }
  REQUIRE(with_zero.contacts[4].start != 0.0);
  REQUIRE(with_zero.contacts[10].j == detail::StiffDamping::no_body);
  const std::vector<std::pair<StiffDampingSolver, bool>> cases = {
      {{.method = Method::gauss_seidel}, false},
      {{.method = Method::gauss_seidel}, true},
      {{.method = Method::accelerated_gradient}, false},
      {{.method = Method::accelerated_gradient}, true},
      {{.method = Method::conjugate_gradient}, false},
      {{.method = Method::multilevel_conjugate_gradient}, false},
      {{.method = Method::gauss_seidel_conjugate_gradient}, false}};
  for (const auto& [solver, clamp] : cases) {
    INFO("method " << static_cast<int>(solver.method) << (clamp ? ", clamped" : ", as printed"));
    const Solved a = solve_network(with_zero, solver, clamp),
                 b = solve_network(without, solver, clamp);
    REQUIRE(a.lambda.size() == 30);
    std::size_t q = 0;
    for (std::size_t k = 0; k < 30; ++k) {
      if (with_zero.contacts[k].c == 0.0) {
        CHECK(a.lambda[k] == 0.0);
      } else {
        CHECK(a.lambda[k] == b.lambda[q]);
        ++q;
      }
    }
    for (std::size_t i = 0; i < full.v.size(); ++i) {
      CHECK(a.v[i].allFinite());
      CHECK(a.v[i] == b.v[i]);
      CHECK(a.w[i] == b.w[i]);
    }
    CHECK(a.report.iterations == b.report.iterations);
    CHECK(a.report.last_contacts == 27);
  }
  // Only dashpot-less contacts: nothing to solve, nothing changes.
  Network none = full;
  none.contacts.resize(4);
  for (auto& c : none.contacts) {
    c.c = 0.0;
    c.elastic = 0.0;
  }
  for (const auto& [solver, clamp] : cases) {
    const Solved s = solve_network(none, solver, clamp);
    for (double x : s.lambda) CHECK(x == 0.0);
    for (std::size_t i = 0; i < full.v.size(); ++i) {
      CHECK(s.v[i] == none.v[i]);
      CHECK(s.w[i] == none.w[i]);
    }
    CHECK(s.report.solves == 0);
  }
}

TEST_CASE(
    "stiff damping's solve: a contact whose dashpot, elastic force or warm start is not finite is "
    "refused "
    "before the solve, naming it",
    "[contact][stiff]") {
  using Method = StiffDampingSolver::Method;
  const double nan = std::numeric_limits<double>::quiet_NaN(),
               inf = std::numeric_limits<double>::infinity();
  for (const int field : {0, 1, 2, 3}) {
    Network net = random_network(5, 10, 30);
    auto& c = net.contacts[6];
    if (field == 0)
      c.c = nan;
    else if (field == 1)
      c.c = -1.0;
    else if (field == 2)
      c.elastic = inf;
    else
      c.start = nan;
    for (const Method method :
         {Method::gauss_seidel, Method::accelerated_gradient, Method::conjugate_gradient,
          Method::multilevel_conjugate_gradient, Method::gauss_seidel_conjugate_gradient}) {
      INFO("field " << field << ", method " << static_cast<int>(method));
      REQUIRE_THROWS_WITH(solve_network(net, {.method = method}, false),
                          grains_test::contains("the stiff damping's contact 6 (bodies") &&
                              grains_test::contains("the solve needs finite values and c >= 0"));
    }
  }
}

// ---- The multilevel method (multilevel_conjugate_gradient; passes/stiff_multilevel.hpp) ----

namespace {
using Method = StiffDampingSolver::Method;

/// solve_network's solve, keeping the solver (its assembled H and hierarchy) for a look.
struct Kept {
  detail::StiffDamping sd;
  Solved s;
};
void solve_kept(const Network& net, StiffDampingSolver settings, Kept& k) {
  k.sd.settings = settings;
  k.sd.clear();
  for (const auto& c : net.contacts) k.sd.add(c);
  k.s = Solved{{}, net.v, net.w, {}};
  k.sd.solve(
      k.s.v, k.s.w, net.v, net.w, net.inv_mass.data(),
      [&](std::uint32_t b) { return net.inv_inertia[b]; }, net.dt, false, 1, 1);
  for (std::size_t q = 0; q < k.sd.size(); ++q) k.s.lambda.push_back(k.sd.impulse(q));
  k.s.report = k.sd.report();
}

/// A column of `depth` layers of 3 x 3 bodies on a floor, about three contacts per body as in the
/// settled bed (3.1): each body on the one below it, the bottom layer on the floor (wall
/// contacts), and one lateral contact per body (to its x neighbour on even x + y + z, its y
/// neighbour on odd); the normals tilted at random by up to ~0.1 rad, the arms off the line of
/// centres by up to `off` R (rotation couples the contacts), the bodies' v*, w* at random, every
/// impulse starting from 0: the network of a bed, whose condition grows with its depth.
Network column_network(int depth, double off_centre = 0.3, std::uint64_t seed = 21) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.5, 2.0);
  constexpr int w = 3;
  constexpr double r = 1e-5;
  Network net;
  auto body = [&](int x, int y, int z) { return static_cast<std::uint32_t>((z * w + y) * w + x); };
  for (int b = 0; b < w * w * depth; ++b) {
    add_random_body(net, rng);
  }
  auto contact = [&](std::uint32_t i, std::uint32_t j, Eigen::Vector3d n) {
    n = (n.normalized() + 0.1 * Eigen::Vector3d(u(rng), u(rng), u(rng))).normalized();
    const Eigen::Vector3d off = off_centre * r * Eigen::Vector3d(u(rng), u(rng), u(rng));
    net.contacts.push_back(
        {i, j, n, -r * n + off, r * n + off, 10.0 * pos(rng), 1e-7 * pos(rng), 0.0});
  };
  for (int z = 0; z < depth; ++z)
    for (int y = 0; y < w; ++y)
      for (int x = 0; x < w; ++x) {
        const std::uint32_t i = body(x, y, z);
        if (z == 0) contact(i, detail::StiffDamping::no_body, {0, 0, 1});
        if ((x + y + z) % 2 == 0 && x > 0) contact(i, body(x - 1, y, z), {1, 0, 0});
        if ((x + y + z) % 2 == 1 && y > 0) contact(i, body(x, y - 1, z), {0, 1, 0});
        if (z > 0) contact(i, body(x, y, z - 1), {0, 0, 1});
      }
  return net;
}
}  // namespace

TEST_CASE(
    "stiff damping's multilevel solve: its assembled H is the matrix-free product's, and it "
    "reaches the dense solution and conjugate gradients' velocities",
    "[contact][stiff][multilevel]") {
  const StiffDampingSolver ml{.method = Method::multilevel_conjugate_gradient, .tolerance = 1e-12},
      cg{.method = Method::conjugate_gradient, .tolerance = 1e-12};
  // Small redundant networks (one level: the coarsest is the whole system, factored densely).
  for (const std::size_t contacts : {std::size_t{20}, std::size_t{40}}) {
    INFO(contacts << " contacts");
    const Network net = random_network(7 + contacts, 10, contacts);
    const Dense d = dense_system(net);
    const std::vector<double> exact = cholesky_solve(d.H, d.ustar);
    Kept k;
    solve_kept(net, ml, k);
    // Every contact here has a dashpot, so the rows are the contacts in order.
    const detail::SparseRows& H = k.sd.system_matrix();
    REQUIRE(H.rows == contacts);
    double top = 0.0, gap = 0.0;
    for (std::size_t a = 0; a < contacts; ++a)
      for (std::size_t b = 0; b < contacts; ++b) {
        top = std::max(top, std::abs(d.H[a][b]));
        gap = std::max(gap, std::abs(H.at(a, b) - d.H[a][b]));
        CHECK(H.at(a, b) == H.at(b, a));  // symmetric to the bit
      }
    CHECK(gap <= 1e-12 * top);
    CHECK(k.s.report.last_residual <= 1e-12);
    CHECK(velocity_error(net, k.s, exact, d) <= 1e-8);
    double worst = 0.0;
    for (std::size_t q = 0; q < contacts; ++q)
      worst = std::max(worst, std::abs(k.s.lambda[q] - exact[q]));
    CHECK(worst <= 1e-6 * max_abs(exact));
  }
  // Bed-like: the random network of 1 500 contacts and a 48-layer column (several levels).
  for (const int which : {0, 1}) {
    const Network net = which == 0 ? random_network(11, 400, 1500) : column_network(48);
    INFO((which == 0 ? "random network" : "column"));
    Kept k;
    solve_kept(net, ml, k);
    const Solved c = solve_network(net, cg, false);
    REQUIRE(k.sd.hierarchy().levels() >= 2);
    REQUIRE(k.s.report.multilevel_builds == 1);
    REQUIRE(k.s.report.multilevel_levels == k.sd.hierarchy().levels());
    CHECK(k.s.report.last_residual <= 1e-12);
    // The assembled H against the matrix-free product, on an arbitrary vector.
    const detail::SparseRows& H = k.sd.system_matrix();
    std::vector<double> x(H.rows), a(H.rows), b;
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (double& v : x) v = 1e-15 * u(rng);
    H.multiply(x.data(), a.data());
    k.sd.system_product(x, b);
    double gap = 0.0, top = 0.0;
    for (std::size_t q = 0; q < H.rows; ++q) {
      gap = std::max(gap, std::abs(a[q] - b[q]));
      top = std::max(top, std::abs(b[q]));
    }
    CHECK(gap <= 1e-12 * top);
    // The two conjugate gradients: the same velocities, the same impulses to the tolerance.
    double vgap = 0.0, vtop = 0.0;
    for (std::size_t q = 0; q < net.v.size(); ++q) {
      vgap = std::max({vgap, (k.s.v[q] - c.v[q]).norm()});
      vtop = std::max(vtop, c.v[q].norm());
    }
    CHECK(vgap <= 1e-8 * vtop);
    double worst = 0.0;
    for (std::size_t q = 0; q < k.s.lambda.size(); ++q)
      worst = std::max(worst, std::abs(k.s.lambda[q] - c.lambda[q]));
    CHECK(worst <= 1e-6 * max_abs(c.lambda));
    // And it takes fewer iterations.
    INFO("multilevel " << k.s.report.last_iterations << " iterations, Jacobi "
                       << c.report.last_iterations);
    CHECK(k.s.report.last_iterations < c.report.last_iterations);
  }
}

TEST_CASE(
    "stiff damping's multilevel solve: its iterations stay bounded as a column deepens, where "
    "Jacobi-preconditioned conjugate gradients' grow",
    "[contact][stiff][multilevel]") {
  // From a cold start at 1e-10 (every impulse from 0), the 3 x 3 column 8, 32 and 192 layers deep
  // (spheres: the arms on the lines of centres): 120, 480 and 2 880 contacts, 2 to 4 levels.
  const StiffDampingSolver ml{.method = Method::multilevel_conjugate_gradient, .tolerance = 1e-10},
      cg{.method = Method::conjugate_gradient, .tolerance = 1e-10};
  std::vector<std::size_t> n_ml, n_cg, n_gs;
  for (const int depth : {8, 32, 192}) {
    const Network net = column_network(depth, 0.0);
    Kept k;
    solve_kept(net, ml, k);
    const Solved c = solve_network(net, cg, false),
                 g = solve_network(
                     net, {.method = Method::gauss_seidel_conjugate_gradient, .tolerance = 1e-10},
                     false);
    n_ml.push_back(k.s.report.last_iterations);
    n_cg.push_back(c.report.last_iterations);
    n_gs.push_back(g.report.last_iterations);
    INFO("depth " << depth << ": multilevel " << n_ml.back() << " iterations ("
                  << k.sd.hierarchy().levels() << " levels), Jacobi " << n_cg.back()
                  << ", symmetric Gauss-Seidel " << n_gs.back());
    CHECK(k.s.report.last_residual <= 1e-10);
    CHECK(g.report.last_residual <= 1e-10);
  }
  INFO("multilevel " << n_ml[0] << ", " << n_ml[1] << ", " << n_ml[2] << "; Jacobi " << n_cg[0]
                     << ", " << n_cg[1] << ", " << n_cg[2] << "; symmetric Gauss-Seidel " << n_gs[0]
                     << ", " << n_gs[1] << ", " << n_gs[2]);

  // Jacobi's grow with the depth (measured 72, 197, 255); the multilevel ones 6 times deeper stay
  // within 1.3 times the 32-deep column's (measured 14, 24, 27), a fifth of Jacobi's or less.
  CHECK(n_cg[2] >= 3 * n_cg[0]);
  CHECK(n_cg[2] > n_cg[1]);
  CHECK(10 * n_ml[2] <= 13 * n_ml[1]);
  CHECK(5 * n_ml[2] <= n_cg[2]);
  // Symmetric Gauss-Seidel's grow as Jacobi's do, at about half of them (measured 39, 97, 127).
  for (std::size_t d = 0; d < 3; ++d) CHECK(10 * n_gs[d] <= 6 * n_cg[d]);
}

namespace {
/// A lattice of touching spheres (radius 10 um, the paper's material, as printed) in a box
/// 4 x 4 wide and `layers` high under gravity: every neighbour pair pressed together from the
/// start (a hair inside contact), so that the contact graph stays as the solve's hierarchy was
/// built for it. Solved by `solver`, on `threads` threads.
using Lattice = Simulation<CollisionSphere, HertzMindlin, ImplicitDamping, BoxWalls, Gravity>;
std::unique_ptr<Lattice> lattice(int layers, const StiffDampingSolver& solver, int threads,
                                 bool particles = true) {
  const double pitch = 2 * radius * (1 - 1e-6);
  auto sim = std::make_unique<Lattice>(
      paper_stiff(false),
      BoxWalls{.lower = {0, 0, 0},
               .upper = {4 * pitch + 2 * radius * 1e-6, 4 * pitch + 2 * radius * 1e-6, 1e-3}},
      Gravity{{0, 0, -1e3}});
  sim->set_stiff_damping_solver(solver);
  if (parallel::available) sim->set_threads(threads);
  sim->set_min_bodies_per_thread(8);
  if (!particles) return sim;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int z = 0; z < layers; ++z)
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x)
        sim->add_particle(CollisionSphere{radius, density},
                          {(x + 0.5) * pitch, (y + 0.5) * pitch, radius * (1 - 1e-6) + z * pitch},
                          Eigen::Quaterniond::Identity(),
                          1e-5 * Eigen::Vector3d(u(rng), u(rng), u(rng)));
  sim->accept_initial_overlaps(true);
  sim->set_expected_impact_speed(1e-3);
  sim->set_time_step(sim->time_step_limit().max_dt);
  sim->initialize();
  return sim;
}
}  // namespace

TEST_CASE(
    "stiff damping's multilevel solve in a scene: the same bits on 1 and 2 threads, its hierarchy "
    "kept while the contact graph stays, and a checkpoint continued bit-identically",
    "[contact][stiff][multilevel][checkpoint]") {
  for (const bool keep : {false, true}) {
    INFO((keep ? "coarse operators kept" : "coarse operators refreshed"));
    const StiffDampingSolver ml{.method = Method::multilevel_conjugate_gradient,
                                .multilevel_keep_coarse = keep};
    auto one = lattice(12, ml, 1);
    one->run(30);
    const StiffDampingReport& r = one->stiff_damping_report();
    INFO("contacts " << r.last_contacts << ", builds " << r.multilevel_builds << ", levels "
                     << r.multilevel_levels << ", iterations " << r.mean_iterations());
    REQUIRE(r.last_contacts > 400);  // past the dense limit: a coarse level
    REQUIRE(r.multilevel_levels >= 2);
    REQUIRE(r.multilevel_builds == 1);  // one graph from the start: built once, reused
    REQUIRE(r.solves == 31);
    REQUIRE(r.max_iterations > 1);
    if (parallel::available) {
      auto two = lattice(12, ml, 2);
      two->run(30);
      CHECK(test::fingerprint(*two) == test::fingerprint(*one));
      CHECK(two->stiff_damping_report().iterations == r.iterations);
    }
    // Saved and continued: the hierarchy rebuilt from the matrix it was built from.
    const auto file =
        std::filesystem::temp_directory_path() /
        (keep ? "grains_stiff_multilevel_keep.grains" : "grains_stiff_multilevel.grains");
    one->save_checkpoint(file);
    auto resumed = lattice(12, ml, 1, false);
    resumed->load_checkpoint(file);
    REQUIRE(test::fingerprint(*resumed) == test::fingerprint(*one));
    one->run(20);
    resumed->run(20);
    CHECK(test::fingerprint(*resumed) == test::fingerprint(*one));
    CHECK(resumed->stiff_damping_report().iterations == one->stiff_damping_report().iterations);
    CHECK(one->stiff_damping_report().multilevel_builds == 1);
    CHECK(resumed->stiff_damping_report().multilevel_builds == 1);
    // A checkpoint of the other method (or the other keep_coarse) is refused, naming the setting.
    StiffDampingSolver other = ml;
    other.multilevel_keep_coarse = !keep;
    auto wrong = lattice(12, other, 1, false);
    REQUIRE_THROWS_WITH(wrong->load_checkpoint(file),
                        grains_test::contains("multilevel_keep_coarse"));
    std::filesystem::remove(file);
  }
}

TEST_CASE(
    "stiff damping's multilevel solve: with the coarse operators kept, its hierarchy outlives "
    "small changes of the contact graph and still reaches conjugate gradients' velocities",
    "[contact][stiff][multilevel]") {
  // The 48-layer column solved, then again with 3 contacts ended and 4 new ones (7 of 864 rows
  // differ: 0.8 %): kept at the default rebuild fraction (5 %), rebuilt at 0 or without
  // multilevel_keep_coarse.
  const Network built = column_network(48);
  Network changed = built;
  for (const std::size_t k : {500, 200, 17}) changed.contacts.erase(changed.contacts.begin() + k);
  const std::size_t bodies = built.v.size();
  std::mt19937_64 rng(8);
  for (std::uint32_t k = 0; k < 4; ++k) {
    auto c = built.contacts[100 + 50 * k];
    c.j = static_cast<std::uint32_t>((c.j + 7 * (k + 1)) % bodies);  // a new pair
    if (c.j == c.i) c.j = (c.j + 1) % static_cast<std::uint32_t>(bodies);
    changed.contacts.insert(changed.contacts.begin() + 300 + 100 * k, c);
  }
  const StiffDampingSolver cg{.method = Method::conjugate_gradient, .tolerance = 1e-12};
  const Solved exact = solve_network(changed, cg, false);
  struct Case {
    bool keep;
    double fraction;
    std::size_t builds;
  };
  for (const Case c : {Case{true, 0.05, 1}, Case{true, 0.0, 2}, Case{false, 0.05, 2}}) {
    INFO("keep_coarse " << c.keep << ", rebuild fraction " << c.fraction);
    Kept k;
    const StiffDampingSolver ml{.method = Method::multilevel_conjugate_gradient,
                                .tolerance = 1e-12,
                                .multilevel_keep_coarse = c.keep,
                                .multilevel_rebuild_fraction = c.fraction};
    solve_kept(built, ml, k);
    REQUIRE(k.sd.hierarchy().levels() >= 2);
    solve_kept(changed, ml, k);
    CHECK(k.s.report.multilevel_builds == c.builds);
    CHECK(k.s.report.solves == 2);
    CHECK(k.s.report.last_residual <= 1e-12);
    REQUIRE(k.sd.system_matrix().rows == changed.contacts.size());
    double gap = 0.0, top = 0.0;
    for (std::size_t q = 0; q < bodies; ++q) {
      gap = std::max(gap, (k.s.v[q] - exact.v[q]).norm());
      top = std::max(top, exact.v[q].norm());
    }
    CHECK(gap <= 1e-8 * top);
  }
  // The rebuild fraction is checked when set.
  using S = Simulation<CollisionSphere, HertzMindlin, ImplicitDamping>;
  S sim(paper_stiff(false));
  for (const double bad : {-0.1, 1.5, std::nan("")})
    REQUIRE_THROWS_WITH(
        sim.set_stiff_damping_solver(
            {.method = Method::multilevel_conjugate_gradient, .multilevel_rebuild_fraction = bad}),
        grains_test::contains("multilevel_rebuild_fraction"));
}

TEST_CASE(
    "stiff damping's multilevel solve: a settling pile, its contact graph changing, continues "
    "bit-identically from a checkpoint with the hierarchy kept across the changes",
    "[contact][stiff][multilevel][checkpoint]") {
  // The jammed pile of the step tests (270 triplets under 2e5 m/s^2, contacts forming and ending
  // every few steps) with the paper's gamma_n as printed.
  HertzMindlin law = test::pile_law();
  law.restitution.reset();
  law.gamma_n = gamma_paper;
  law.stiff_damping = true;
  law.clamp_normal_force = false;
  const StiffDampingSolver ml{.method = Method::multilevel_conjugate_gradient,
                              .multilevel_keep_coarse = true,
                              .multilevel_rebuild_fraction = 0.2};
  auto make = [&](bool particles) {
    auto s = test::stiff_pile_scene(law, 270);
    s->set_stiff_damping_solver(ml);
    if (particles) {
      test::place_jammed(*s, 270, test::shuffled_cells(270));
      s->initialize();
    }
    return s;
  };
  auto first = make(true);
  first->run(300);
  const auto file = std::filesystem::temp_directory_path() / "grains_stiff_multilevel_pile.grains";
  first->save_checkpoint(file);
  auto second = make(false);
  second->load_checkpoint(file);
  const std::size_t builds_at_save = first->stiff_damping_report().multilevel_builds;
  const auto at_save = test::touching(*first);
  first->run(200);
  second->run(200);
  CHECK(test::fingerprint(*second) == test::fingerprint(*first));
  const StiffDampingReport& r = first->stiff_damping_report();
  std::size_t changed = 0;
  for (const auto& c : test::touching(*first)) changed += at_save.count(c) == 0;
  INFO("solves " << r.solves << ", builds " << r.multilevel_builds << " (" << builds_at_save
                 << " at the save), levels " << r.multilevel_levels << ", contacts "
                 << r.last_contacts << ", formed after the save " << changed);
  CHECK(second->stiff_damping_report().iterations == r.iterations);
  CHECK(second->stiff_damping_report().multilevel_builds == r.multilevel_builds);
  REQUIRE(r.last_contacts > 400);
  REQUIRE(r.multilevel_levels >= 2);
  REQUIRE(changed > 5);                         // the graph changed after the save
  REQUIRE(r.multilevel_builds < r.solves / 4);  // and the hierarchy was kept across changes
  std::filesystem::remove(file);
}

}  // namespace file_test_stiff_damping
