// contact::DmtAdhesion (Derjaguin-Muller-Toporov: Hertz plus a constant pull 2 pi w R*) in
// grains::ContactModel, whose clamp at zero then cuts only the damping's pull: a sphere hanging
// under a ceiling at the analytic overlap, the pull-off force, the clamp's rule contact by
// contact and in the lanes, the time-step limits, the energy terms and the thread count.
#include <bit>
#include <cmath>
#include <filesystem>
#include <grains/boundary/box_walls.hpp>
#include <grains/boundary/gravity.hpp>
#include <grains/contact/contact_model.hpp>
#include <grains/contact/parts/dmt_adhesion.hpp>
#include <grains/contact/parts/hertz.hpp>
#include <grains/contact/parts/mindlin_deresiewicz.hpp>
#include <grains/contact/parts/viscous.hpp>
#include <grains/drivers/collision.hpp>
#include <grains/engine/scene_checkpoint.hpp>
#include <grains/simulation.hpp>
#include <random>
#include <vector>

#include "contact/history_columns.hpp"
#include "grains_test.hpp"
#include "step/particles.hpp"
#include "step/pile.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_dmt_adhesion {

using namespace grains;
using grains_test::close;

namespace {

using Dmt = ContactModel<contact::DmtAdhesion, contact::Viscous>;
static_assert(ContactLaw<Dmt>);
static_assert(may_pull<contact::DmtAdhesion> && !may_pull<contact::Hertz>);

// A stiff micrometre sphere of weak adhesion, inside DMT's range: E* = Y / (2 (1 - nu^2)) =
// 5.49e10 Pa, Tabor's parameter (R w^2 / (E*^2 z0^3))^{1/3} = 0.07 for z0 = 0.3 nm.
constexpr double radius = 1e-6, density = 2500.0, young = 1e11, nu = 0.3, w = 0.005;
constexpr double gamma_n = 4e-9;  // [s]: damping ratio about 0.5 at the hanging overlap
const double e_star = young / (2.0 * (1.0 - nu * nu));
const double mass = density * 4.0 / 3.0 * M_PI * radius * radius * radius;
const double pull = 2.0 * M_PI * w * radius;  // the DMT pull-off force at R* = R (a wall) [N]

Dmt dmt_law() {
  Dmt law;
  law.normal = {.young_modulus = young, .poisson_ratio = nu, .work_of_adhesion = w};
  law.damping.gamma_n = gamma_n;
  return law;
}

/// The overlap at which the Hertz force is f [N] at R* = R: (f / (4/3 E* sqrt(R)))^{2/3} [m].
double hertz_overlap(double f) {
  return std::pow(f / (4.0 / 3.0 * e_star * std::sqrt(radius)), 2.0 / 3.0);
}

struct Hanging {
  double overlap;   ///< [m]
  double speed;     ///< |v_z| [m/s]
  double elastic;   ///< the contact energy reported [J]
  double drift;     ///< E_total(end) - E_total(0) [J]
  double z_change;  ///< z(end) - z(0) [m]
};

/// A sphere under a ceiling at z = 0, gravity g [m/s^2] downwards, started at rest at overlap
/// d0 [m], run for `duration` [s] at the safe step for impacts at 0.01 m/s (the hanging sphere's
/// speeds are below 1e-2 m/s: its overlap, 4e-11 m, times its frequency, 2.5e8 /s).
Hanging hang(const Dmt& law, double g, double d0, double duration) {
  const double side = 10.0 * radius;
  Simulation<grains::test::SolidSphere, Dmt, BoxWalls, Gravity> sim{
      law, BoxWalls{.lower = {-side, -side, -1e3 * radius}, .upper = {side, side, 0.0}},
      Gravity{{0.0, 0.0, -g}}};
  sim.add_particle(grains::test::SolidSphere{radius, density}, {0.0, 0.0, -radius + d0});
  sim.accept_initial_overlaps(true);
  sim.set_expected_impact_speed(0.01);
  sim.set_time_step(sim.time_step_limit().max_dt);
  sim.initialize();
  const double e0 = sim.energy().total(), z0 = sim.bodies().z[0];
  sim.run(static_cast<std::size_t>(duration / sim.time_step()));
  const double z = sim.bodies().z[0];
  return {z + radius, std::abs(sim.bodies().vz[0]), sim.energy().elastic, sim.energy().total() - e0,
          z - z0};
}

}  // namespace

TEST_CASE("a DMT sphere hangs under a ceiling at the analytic overlap with the clamp on",
          "[contact][dmt]") {
  // Hanging: F_Hertz(d) - 2 pi w R = -m g, so d = hertz_overlap(2 pi w R - m g), where the
  // contact's elastic force is tensile (-m g): the clamp at zero would let the sphere fall.
  const Dmt law = dmt_law();
  REQUIRE(law.clamp_normal_force);
  const double g = 0.5 * pull / mass;  // a strong body force: m g = half the pull-off force
  const double d_eq = hertz_overlap(pull - mass * g);
  const Hanging h = hang(law, g, 0.5 * d_eq, 1e-6);
  INFO("overlap " << h.overlap << " m, analytic " << d_eq << " m");
  REQUIRE(std::abs(h.overlap - d_eq) <= 1e-9 * d_eq);
  REQUIRE(h.speed <= 1e-9 * d_eq * 2.5e8);
  // The energy terms: the contact stores 2/5 F_Hertz d - 2 pi w R d (negative here), and the
  // total (with the damping's work) is conserved to the step's error.
  const double u_eq = 0.4 * (pull - mass * g) * d_eq - pull * d_eq;
  REQUIRE(h.elastic < 0.0);
  REQUIRE(close(h.elastic, u_eq, 1e-8, 0.0));
  INFO("energy drift " << h.drift << " J of " << std::abs(u_eq));
  REQUIRE(std::abs(h.drift) <= 1e-3 * std::abs(u_eq));
}

TEST_CASE("a DMT sphere holds below the pull-off force 2 pi w R and falls above it",
          "[contact][dmt]") {
  const Dmt law = dmt_law();
  for (const double ratio : {0.999, 1.001}) {
    const double g = ratio * pull / mass;
    const double d_eq = hertz_overlap(pull * (1.0 - 0.999));
    const Hanging h = hang(law, g, 0.5 * d_eq, 2e-6);
    INFO("m g / (2 pi w R) = " << ratio << ": overlap " << h.overlap << " m");
    if (ratio < 1.0) {
      REQUIRE(std::abs(h.overlap - d_eq) <= 1e-6 * d_eq);
    } else {
      REQUIRE(h.overlap < -radius);  // parted and falling
    }
  }
}

TEST_CASE("the clamp of a part that may pull cuts the damping's pull, never the part's",
          "[contact][dmt][clamp]") {
  // One contact on its first step (v_n now = v_n): F_n = max(F_el + c v_n, min(F_el, 0)), with
  // F_el = 4/3 E* sqrt(R*) d^{3/2} - 2 pi w R* and c = gamma_n 2 E* sqrt(R* d) written out here.
  const double r = 0.5 * radius, m = 0.5 * mass;
  const double f_c = 2.0 * M_PI * w * r;
  const double d_zero = std::pow(f_c / (4.0 / 3.0 * e_star * std::sqrt(r)), 2.0 / 3.0);
  for (const bool clamp : {true, false})
    for (const double d : {0.01 * d_zero, 0.5 * d_zero, 2.0 * d_zero, 10.0 * d_zero})
      for (const double vn : {-10.0, -1e-3, 0.0, 1e-3, 10.0}) {
        Dmt law = dmt_law();
        law.clamp_normal_force = clamp;
        const double f_el = 4.0 / 3.0 * e_star * std::sqrt(r) * d * std::sqrt(d) - f_c;
        const double f_d = gamma_n * 2.0 * e_star * std::sqrt(r * d) * vn;
        const double floor = std::min(f_el, 0.0);
        const double expected = clamp ? std::max(f_el + f_d, floor) : f_el + f_d;
        const Eigen::Vector3d n(0.0, 0.0, 1.0);
        const ContactPoint p{n, d, r, m, -vn * n};
        Dmt::History h;
        const ContactForce f = law.force(p, h, 1e-10);
        INFO("clamp " << clamp << " d / d_zero " << d / d_zero << " v_n " << vn << ": F_n "
                      << f.force.z() << " expected " << expected);
        REQUIRE(close(f.force.z(), expected, 1e-12, f_c));
        // Never a pull beyond the part's own where clamped; and the part's pull is kept.
        if (clamp) REQUIRE(f.force.z() >= floor - 1e-12 * f_c);
        const double part = law.prepared().n.elastic<double>(d, r).force;  // the model's F_el
        if (clamp && part < 0.0 && vn < 0.0) {  // the damping's pull cut, all of it
          REQUIRE(close(f.force.z(), part, 1e-12, f_c));
          REQUIRE(std::abs(h.damping) <= 1e-12 * f_c);
        }
        // The damping force kept in the history is what acted.
        REQUIRE(close(h.damping, f.force.z() - f_el, 1e-12, f_c));
      }
  // Pull-off: at first touch the force is -2 pi w R*.
  Dmt::History fresh;
  const ContactForce touch = dmt_law().force(
      {Eigen::Vector3d::UnitZ(), 1e-9 * d_zero, r, m, Eigen::Vector3d::Zero()}, fresh, 1e-10);
  REQUIRE(close(touch.force.z(), -f_c, 1e-12, 0.0));
}

TEST_CASE("a DMT composition's lanes give every contact what force() gives it alone",
          "[contact][dmt][lanes]") {
  using Law = ContactModel<contact::DmtAdhesion, contact::Viscous, contact::MindlinDeresiewicz>;
  Law law;
  law.normal = {.young_modulus = young, .poisson_ratio = nu, .work_of_adhesion = w};
  law.damping.gamma_n = gamma_n;
  law.tangential.friction = 0.3;
  const auto k = law.prepared();
  const std::size_t n = 37;
  const double dt = 1e-10, f_c = 2.0 * M_PI * w * 0.5 * radius;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Law::History> alone(n), lanes(n);
  std::size_t tensile = 0, cut = 0;
  for (int step = 0; step < 4; ++step) {
    std::vector<double> nx(n), ny(n), nz(n), d(n), r(n), m(n), vx(n), vy(n), vz(n);
    std::vector<double> fx(n), fy(n), fz(n), el(n), dd(n), fd(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d nn = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
      nx[i] = nn.x(), ny[i] = nn.y(), nz[i] = nn.z();
      d[i] = 1e-11 * std::pow(100.0, 0.5 * (1.0 + u(rng)));  // around F_el = 0 (d = 2.3e-11 m)
      r[i] = 0.5 * radius * (1.0 + 0.2 * u(rng));
      m[i] = 0.5 * mass * (1.0 + 0.2 * u(rng));
      vx[i] = u(rng), vy[i] = u(rng), vz[i] = u(rng);
    }
    std::vector<double> columns = grains::test::to_columns(lanes);
    const ContactLanes c{n,         nx.data(), ny.data(), nz.data(), d.data(),       r.data(),
                         m.data(),  vx.data(), vy.data(), vz.data(), fx.data(),      fy.data(),
                         fz.data(), el.data(), dd.data(), fd.data(), columns.data(), n};
    k.force_lanes(c, dt);
    grains::test::from_columns(columns, lanes);
    for (std::size_t i = 0; i < n; ++i) {
      const ContactPoint p{Eigen::Vector3d(nx[i], ny[i], nz[i]), d[i], r[i], m[i],
                           Eigen::Vector3d(vx[i], vy[i], vz[i])};
      const ContactForce f = law.force(p, alone[i], dt);
      INFO("step " << step << " contact " << i);
      REQUIRE(close(fx[i], f.force.x(), 1e-12, f_c));
      REQUIRE(close(fy[i], f.force.y(), 1e-12, f_c));
      REQUIRE(close(fz[i], f.force.z(), 1e-12, f_c));
      REQUIRE(close(el[i], f.elastic_energy, 1e-12, std::abs(f.elastic_energy)));
      REQUIRE(close(lanes[i].damping, alone[i].damping, 1e-12, f_c));
      const double fn = f.force.dot(p.normal);
      tensile += fn < 0.0;
      cut += alone[i].damping == 0.0 && fn < 0.0;
    }
  }
  // Both regimes met the lanes: tensile contacts, and some whose damping's pull was cut.
  CHECK(tensile > 0);
  CHECK(cut > 0);
}

TEST_CASE("implicit damping with a part that may pull is refused where the clamp would cut it",
          "[contact][dmt]") {
  Dmt law = dmt_law();
  law.damping.implicit = true;
  REQUIRE_THROWS_WITH(law.validate(), grains_test::contains("may pull"));
  law.clamp_normal_force = false;  // Eq. 5 as printed: the solve has no bound
  REQUIRE_NOTHROW(law.validate());
  Dmt bad = dmt_law();
  bad.normal.work_of_adhesion = -1.0;
  REQUIRE_THROWS_WITH(bad.validate(), grains_test::contains("work_of_adhesion"));
}

TEST_CASE("a DMT impact: the largest overlap and the duration bound of the time-step limit",
          "[contact][dmt]") {
  // Two spheres, undamped, at 0.05 m/s: the pull deepens the impact beyond Hertz's and the
  // contact lasts longer than the Hertz impact of the same largest overlap (the limit's bound).
  ContactModel<contact::DmtAdhesion, contact::Undamped> law;
  law.normal = {.young_modulus = young, .poisson_ratio = nu, .work_of_adhesion = w};
  law.steps_per_contact = 200;
  const contact::CollisionSetup setup{
      .radius1 = radius, .radius2 = radius, .density = density, .speed = 0.05};
  const auto res = contact::simulate_collision(law, setup);
  const double m = 0.5 * mass, r = 0.5 * radius;
  const double d_max = law.normal.max_overlap(m, r, 0.05);
  // The energy balance at the largest overlap, written out: 8/15 E* sqrt(R*) d^{5/2} - F_c d.
  const double a = 8.0 / 15.0 * e_star * std::sqrt(r), f_c = 2.0 * M_PI * w * r;
  REQUIRE(close(a * std::pow(d_max, 2.5) - f_c * d_max, 0.5 * m * 0.05 * 0.05, 1e-12, 0.0));
  REQUIRE(d_max > contact::Hertz{young, nu}.max_overlap(m, r, 0.05));
  INFO("largest overlap " << res.max_overlap << " m, predicted " << d_max << " m");
  REQUIRE(res.separated);
  REQUIRE(close(res.max_overlap, d_max, 1e-3, 0.0));
  REQUIRE(res.contact_duration >= law.normal.contact_duration(m, r, 0.05));
  // Elastic: out at the speed it came in, the pull's work in and out cancelling.
  REQUIRE(res.restitution_normal == Approx(1.0).epsilon(2e-3));
  // The energy error is the pull's jump at touch and at parting: at most F_c v dt at each, where
  // the step takes the jump a part of a step early or late.
  const double bound = 2.0 * f_c * 0.05 * res.dt / res.kinetic_before;
  INFO("energy error " << res.energy_error << ", bound " << bound);
  REQUIRE(std::abs(res.energy_error) <= bound);
}

TEST_CASE(
    "a pile of adhesive triplets gives the same bits on 1 and 2 threads and from a checkpoint",
    "[contact][dmt]") {
  using Law = ContactModel<contact::DmtAdhesion, contact::Viscous, contact::MindlinDeresiewicz>;
  Law law;
  law.normal = {.young_modulus = 1e8, .poisson_ratio = 0.3, .work_of_adhesion = 0.01};
  law.damping.gamma_n = 2e-9;
  law.tangential.friction = 0.3;
  law.max_overlap_ratio = 10.0;  // the pile's impacts (grains::test::pile_law)
  const auto file = std::filesystem::temp_directory_path() / "grains_test_dmt_pile.grains";
  auto run = [&](int threads, bool resume) {
    auto s = grains::test::pile_scene(law, 27);
    if (parallel::available) s->set_threads(threads);
    if (resume) {
      s->load_checkpoint(file);
    } else {
      grains::test::place_jammed(*s, 27, grains::test::shuffled_cells(27));
      s->run(1000);
      if (threads == 1) s->save_checkpoint(file);
    }
    s->run(1000);
    INFO("contacts " << s->contact_count());
    REQUIRE(s->contact_count() > 10);  // each began tensile: the pull acts from first touch
    return std::pair{s->bodies(), s->energy().elastic};
  };
  const auto [a, ea] = run(1, false);
  const auto [b, eb] = run(2, false);
  const auto [c, ec] = run(1, true);
  std::filesystem::remove(file);
  auto bits = [](double v) { return std::bit_cast<std::uint64_t>(v); };
  REQUIRE(bits(ea) == bits(eb));
  REQUIRE(bits(ea) == bits(ec));
  for (std::size_t i = 0; i < a.size(); ++i) {
    INFO("body " << i);
    REQUIRE(bits(a.x[i]) == bits(b.x[i]));
    REQUIRE(bits(a.y[i]) == bits(b.y[i]));
    REQUIRE(bits(a.z[i]) == bits(b.z[i]));
    REQUIRE(bits(a.vz[i]) == bits(b.vz[i]));
    REQUIRE(bits(a.wx[i]) == bits(b.wx[i]));
    REQUIRE(bits(a.z[i]) == bits(c.z[i]));
    REQUIRE(bits(a.vz[i]) == bits(c.vz[i]));
  }
}

}  // namespace file_test_dmt_adhesion
