// Energy bookkeeping through the full step: long-range crossings of Eq. 9's window, the strongest
// cohesion, and the neighbour list's history carry-over.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <grains/boundary/box_walls.hpp>
#include <grains/boundary/gravity.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/engine/scene_checkpoint.hpp>
#include <grains/longrange/coarse_lennard_jones.hpp>
#include <grains/neighbor/linked_cells.hpp>
#include <grains/simulation.hpp>
#include <memory>
#include <random>

#include "grains_test.hpp"
#include "step/fingerprint.hpp"
#include "step/particles.hpp"
#include "step/pile.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_energy {

using namespace grains;
using namespace grains::test;

namespace {
HertzMindlin paper_law(double e, double mu = 0.3) {
  return HertzMindlin{.young_modulus = 1e8, .poisson_ratio = 0.3, .friction = mu, .restitution = e};
}
constexpr double r_eff = 3.15e-7;
/// Eq. 9 force magnitude at 2 R_eff for m spheres per body, per unit epsilon [N/J].
double force_at_inner_per_epsilon(double m) {
  const double sigma = std::pow(2.0, -5.0 / 6.0) * r_eff, s = sigma / (2 * r_eff);
  return m * 24.0 / sigma * std::abs(2 * std::pow(s, 13) - std::pow(s, 7));
}
}  // namespace

TEST_CASE("a pair crossing Eq. 9's window at 3 and 2 R_eff: the jumps are bounded and reported",
          "[step][long-range][hard]") {
  // Two 0.1 um spheres approach head-on, enter the attractive window at 3 R_eff, leave it at
  // 2 R_eff, collide elastically at 0.2 um, and go back out through both edges. V is continuous,
  // the force jumps at both edges: each crossing step does work that differs from the change of V
  // by at most |jump| v dt, which the bookkeeping reports as long_range_jumps.
  const SolidSphere ball{1e-7};
  const double g = 9.81;
  // From the cohesion the example offers at its strongest (LJ force 10 weights at 2 R_eff) to a
  // hundred times that.
  for (double zeta : {10.0, 1000.0}) {
    const double eps = zeta * ball.mass() * g / force_at_inner_per_epsilon(1.0);
    const CoarseLennardJones lj{.epsilon = eps, .effective_radius = r_eff};
    Simulation<SolidSphere, HertzMindlin, CoarseLennardJones> sim{paper_law(1.0, 0.0), lj};
    const double v = 0.02;
    sim.add_particle(ball, {0, 0, 0}, Eigen::Quaterniond::Identity(), {0.5 * v, 0, 0});
    sim.add_particle(ball, {3.3 * r_eff, 0, 0}, Eigen::Quaterniond::Identity(), {-0.5 * v, 0, 0});
    const double ms = 0.5 * ball.mass();
    const double v_max = std::sqrt(v * v + 2 * std::abs(lj.energy(2 * r_eff, 1.0)) / ms);
    sim.set_expected_impact_speed(v_max);
    sim.set_time_step(sim.time_step_limit().max_dt);
    sim.initialize();
    const auto e0 = sim.energy();
    const double travel = 2 * (3.3 * r_eff - 2e-7) / v;
    sim.run(static_cast<std::size_t>(travel / sim.time_step()));
    const auto e1 = sim.energy();
    const double d = sim.bodies().x[1] - sim.bodies().x[0];
    INFO("zeta " << zeta << " distance " << d / r_eff << " R_eff, jumps " << e1.long_range_jumps
                 << " J, kinetic " << e0.kinetic() << " -> " << e1.kinetic());
    REQUIRE(d > 3 * r_eff);  // came back out through both edges
    const double bound = lj.crossing_energy_error_bound(1.0, v_max, sim.time_step());
    REQUIRE(std::abs(e1.long_range_jumps) <= 4 * bound);
    REQUIRE(e1.long_range == 0.0);
    // Mechanical energy: conserved up to the jumps and the Hertz integrator's tolerance.
    const double q =
        sim.time_step() / HertzMindlin(paper_law(1.0)).contact_duration(ms, 5e-8, v_max);
    const double raw = e1.kinetic() + e1.potential() - (e0.kinetic() + e0.potential());
    REQUIRE(std::abs(raw) <= 4 * bound + 3 * q * q * e0.kinetic());
    REQUIRE(std::abs(e1.total() - e0.total()) <= 3 * q * q * e0.kinetic() + 1e-9 * std::abs(raw));
    REQUIRE(std::abs(sim.bodies().vx[1] - sim.bodies().vx[0] - v) <=
            0.01 * v + 4 * bound / (ms * v));
  }
}

TEST_CASE("each body's energy ledger: its contact's Hertz energy and dissipation, one body each",
          "[step][energy]") {
  // Two 0.1 um spheres collide head-on with restitution 0.5. The contact's terms go to one body's
  // ledger (the owner of sphere i), the other's stays zero; mid-collision its elastic energy is
  // Hertz's 8/15 E* sqrt(R*) d^(5/2) of the overlap d, and after the collision no energy is stored
  // in either while the damping work stays where it was dissipated.
  const SolidSphere ball{1e-7};
  const HertzMindlin law = paper_law(0.5, 0.0);
  Simulation<SolidSphere, HertzMindlin> sim{law};
  const double v = 0.2, r = 1e-7;
  sim.add_particle(ball, {0, 0, 0}, Eigen::Quaterniond::Identity(), {0.5 * v, 0, 0});
  sim.add_particle(ball, {2 * r + 1e-9, 0, 0}, Eigen::Quaterniond::Identity(), {-0.5 * v, 0, 0});
  sim.set_expected_impact_speed(v);
  sim.set_time_step(sim.time_step_limit().max_dt);
  sim.initialize();
  const double e_star = law.young_modulus / (2 * (1 - law.poisson_ratio * law.poisson_ratio));
  bool touched = false;
  double damping_at_end = 0.0, kinetic_after = 0.0;
  const double kinetic_before = sim.energy().kinetic();
  for (int n = 0; n < 100000; ++n) {
    sim.step();
    const BodyArrays& b = sim.bodies();
    const double d = 2 * r - (b.x[1] - b.x[0]);
    const auto e = sim.energy();
    if (d > 0.0) {
      touched = true;
      const double u = 8.0 / 15.0 * e_star * std::sqrt(0.5 * r) * std::pow(d, 2.5);
      INFO("step " << n << " overlap " << d << " m: ledgers " << b.contact_elastic[0] << ", "
                   << b.contact_elastic[1] << " J, Hertz " << u << " J");
      // Exactly one body holds the contact's terms; the report is its ledger.
      REQUIRE(std::min(b.contact_elastic[0], b.contact_elastic[1]) == 0.0);
      const std::size_t holder = b.contact_elastic[0] > 0.0 ? 0 : 1;
      REQUIRE(b.contact_damping[1 - holder] == 0.0);
      REQUIRE(e.elastic == b.contact_elastic[holder]);
      REQUIRE(e.dissipated_damping == b.contact_damping[holder]);
      if (d > 1e-6 * r)  // not at the edge, where the touch test's rounding decides
        REQUIRE(grains_test::close(b.contact_elastic[holder], u, 1e-12, u));
    } else if (touched) {
      REQUIRE(b.contact_elastic[0] == 0.0);
      REQUIRE(b.contact_elastic[1] == 0.0);
      REQUIRE(e.elastic == 0.0);
      damping_at_end = e.dissipated_damping;
      kinetic_after = e.kinetic();
      break;
    }
  }
  REQUIRE(touched);
  const double k0 = 0.5 * (0.5 * ball.mass()) * v * v;
  // The damping did the work the relative motion lost, to the leapfrog's O(q^2) energy error
  // (q: the step over the contact's duration), and restitution 0.5 took three quarters of it
  // (to the accuracy of the damping's fit of e, Tsuji's alpha(e)).
  const double q = sim.time_step() / law.contact_duration(0.5 * ball.mass(), 0.5 * r, v);
  INFO("dissipated " << damping_at_end << " J, kinetic lost " << kinetic_before - kinetic_after
                     << " J, q " << q);
  REQUIRE(std::abs(damping_at_end - (kinetic_before - kinetic_after)) <= 3 * q * q * k0);
  REQUIRE(grains_test::close(damping_at_end, 0.75 * k0, 0.01, k0));
}

TEST_CASE(
    "without energy tracking: the same trajectory to the bit, energy() refused, kept by "
    "a checkpoint",
    "[step][energy][checkpoint]") {
  // A pile colliding at once (contacts forming and ending, walls): the run that tracks no energies
  // follows the one that does to the bit (every body array but the ledgers, every contact), its
  // ledgers stay zero, and its energy() is refused naming the setter. A checkpoint of it resumes
  // without tracking, on the same trajectory.
  using Pile = Simulation<PaperTriplet, HertzMindlin, LinkedCells, BoxWalls, Gravity>;
  const int n = 90;
  auto make = [&](bool tracking) {
    auto s = std::make_unique<Pile>(pile_law(), LinkedCells{},
                                    BoxWalls{.lower = {0, 0, 0}, .upper = pile_box(n)},
                                    Gravity{{0, 0, -2e5}});
    s->set_energy_tracking(tracking);
    place_jammed(*s, n, shuffled_cells(n));
    return s;
  };
  auto on = make(true), off = make(false);
  REQUIRE(on->settings().energy_tracking);
  REQUIRE_FALSE(off->settings().energy_tracking);
  on->initialize();
  off->initialize();
  REQUIRE_THROWS_WITH(off->energy(), grains_test::contains("set_energy_tracking(true)"));
  REQUIRE_THROWS_WITH(on->set_energy_tracking(false), grains_test::contains("before initialize()"));
  const auto file = std::filesystem::temp_directory_path() / "grains_test_energy_tracking.ckpt";
  std::size_t contacts = 0, walls = 0;
  for (int chunk = 0; chunk < 4; ++chunk) {
    on->run(300);
    off->run(300);
    INFO("after " << on->step_count() << " steps");
    REQUIRE(trajectory(*off) == trajectory(*on));
    contacts += on->contact_count();
    walls += on->wall_contact_count();
    if (chunk == 1) off->save_checkpoint(file);
  }
  REQUIRE(contacts > 0);
  REQUIRE(walls > 0);
  REQUIRE(on->energy().dissipated() > 0.0);
  const BodyArrays& b = off->bodies();
  for (const auto* a : {&b.contact_elastic, &b.contact_damping, &b.contact_friction})
    REQUIRE(std::all_of(a->begin(), a->end(), [](double v) { return v == 0.0; }));

  auto resumed = std::make_unique<Pile>(pile_law(), LinkedCells{},
                                        BoxWalls{.lower = {0, 0, 0}, .upper = pile_box(n)},
                                        Gravity{{0, 0, -2e5}});
  resumed->load_checkpoint(file);
  std::filesystem::remove(file);
  REQUIRE_FALSE(resumed->settings().energy_tracking);
  REQUIRE_THROWS_WITH(resumed->energy(), grains_test::contains("set_energy_tracking(true)"));
  resumed->run(600);
  REQUIRE(trajectory(*resumed, true) == trajectory(*off, true));
}

TEST_CASE("strongest cohesion: a cluster of triplets under gravity and LJ force ~10 weights",
          "[step][long-range][hard]") {
  // The paper's zeta_LJ ~ 10 (its epsilon = 50): the attraction at 2 R_eff is ten triplet weights.
  const PaperTriplet t{};
  const double g = 9.81;
  const double eps = 10 * t.mass() * g / force_at_inner_per_epsilon(3.0);
  using Sim =
      Simulation<PaperTriplet, HertzMindlin, CoarseLennardJones, LinkedCells, BoxWalls, Gravity>;
  Sim sim{paper_law(0.5), CoarseLennardJones{.epsilon = eps, .effective_radius = r_eff},
          LinkedCells{}, BoxWalls{.lower = {0, 0, 0}, .upper = {4e-6, 4e-6, 4e-6}},
          Gravity{{0, 0, -g}}};
  std::mt19937 rng(7);
  std::normal_distribution<double> n01;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k) {
        const Eigen::Quaterniond q(
            Eigen::Vector4d(n01(rng), n01(rng), n01(rng), n01(rng)).normalized());
        sim.add_particle(t, {1.6e-6 + 0.85e-6 * i, 1.6e-6 + 0.85e-6 * j, 0.5e-6 + 0.85e-6 * k}, q);
      }
  sim.set_time_step(sim.time_step_limit().max_dt);
  sim.initialize();
  const auto e0 = sim.energy();
  sim.run(100000);
  const auto e1 = sim.energy();
  const double scale =
      e1.dissipated() + std::abs(e1.long_range) + std::abs(e1.field_potential - e0.field_potential);
  INFO("dissipated " << e1.dissipated() << " V " << e1.long_range << " jumps "
                     << e1.long_range_jumps << " error " << e1.total() - e0.total() << " of scale "
                     << scale);
  REQUIRE(std::isfinite(e1.total()));
  REQUIRE(scale > 0.0);
  REQUIRE(std::abs(e1.total() - e0.total()) <= 2e-3 * scale);
  REQUIRE(e1.dissipated_damping >= 0.0);
}

TEST_CASE("linked cells with many rebuilds give bit for bit the all-pairs trajectory",
          "[step][neighbor]") {
  // Both pair lists are sorted by (i, j), so the contacts are summed in the same order: any
  // history lost or misplaced at a rebuild would change the trajectory.
  auto make = [](auto& sim) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 5; ++k) {
          const double r = 0.6e-3 + 0.4e-3 * u(rng);
          sim.add_particle(SolidSphere{r, 2500},
                           {2.4e-3 * (i + 1), 2.4e-3 * (j + 1), 2.4e-3 * (k + 1)},
                           Eigen::Quaterniond::Identity(),
                           {0.05 * (u(rng) - 0.5), 0.05 * (u(rng) - 0.5), 0.05 * (u(rng) - 0.5)});
        }
    sim.set_expected_impact_speed(0.5);
  };
  // The soft material's 0.5 m/s impacts overlap 0.13 R*, a little past the small-strain default.
  const HertzMindlin law{.young_modulus = 1e7,
                         .poisson_ratio = 0.3,
                         .friction = 0.4,
                         .restitution = 0.6,
                         .max_overlap_ratio = 0.2};
  const BoxWalls box{.lower = {0, 0, 0}, .upper = {9.6e-3, 9.6e-3, 14e-3}};
  Simulation<SolidSphere, HertzMindlin, LinkedCells, BoxWalls, Gravity> cells{law, LinkedCells{},
                                                                              box, Gravity{}};
  Simulation<SolidSphere, HertzMindlin, BoxWalls, Gravity> all{law, box, Gravity{}};
  make(cells);
  make(all);
  const double dt = std::min(cells.time_step_limit().max_dt, all.time_step_limit().max_dt);
  cells.set_time_step(dt);
  all.set_time_step(dt);
  std::size_t max_contacts = 0;
  for (int n = 0; n < 40; ++n) {
    cells.run(500);
    all.run(500);
    max_contacts = std::max(max_contacts, all.contact_count());
    REQUIRE(cells.contact_count() == all.contact_count());
  }
  INFO("rebuilds " << cells.rebuild_count() << ", most contacts " << max_contacts << " dt " << dt
                   << " wall contacts " << all.wall_contact_count() << " z0 " << all.bodies().z[0]);
  REQUIRE(cells.rebuild_count() > 20);
  REQUIRE(max_contacts > 10);
  for (std::size_t b = 0; b < all.body_count(); ++b) {
    REQUIRE(cells.bodies().position(b) == all.bodies().position(b));
    REQUIRE(cells.bodies().omega_world(b) == all.bodies().omega_world(b));
  }
}

TEST_CASE("long_range_force: each body feels Eq. 9 of its partner, equal and opposite",
          "[step][long-range]") {
  // Three spheres about 2.5 R_eff apart (inside the window), the outer pair about 5 R_eff apart
  // (outside; the middle one bent off the line): each outer sphere feels only the middle one,
  // which feels the reaction of both.
  const SolidSphere ball{1e-7};
  const CoarseLennardJones lj{.epsilon = 1e-20, .effective_radius = r_eff};
  Simulation<SolidSphere, CoarseLennardJones> sim{lj};
  for (int k = 0; k < 3; ++k) sim.add_particle(ball, {2.5 * r_eff * k, 0.1 * r_eff * k * k, 0});
  CHECK_THROWS_WITH(sim.long_range_force(0), grains_test::contains("initialize()"));
  sim.set_time_step(1e-9);
  sim.initialize();
  const Eigen::Vector3d x0 = sim.bodies().position(0), x1 = sim.bodies().position(1),
                        x2 = sim.bodies().position(2);
  // force(r, m) > 0 repels, along the line from the partner.
  const auto on = [&](const Eigen::Vector3d& xi, const Eigen::Vector3d& xj) {
    const Eigen::Vector3d d = xi - xj;
    return Eigen::Vector3d(lj.force(d.norm(), 1.0) * d.normalized());
  };
  const Eigen::Vector3d f0 = on(x0, x1), f2 = on(x2, x1);
  REQUIRE(f0.norm() > 0.0);
  CHECK((sim.long_range_force(0) - f0).norm() <= 1e-12 * f0.norm());
  CHECK((sim.long_range_force(2) - f2).norm() <= 1e-12 * f2.norm());
  CHECK((sim.long_range_force(1) + f0 + f2).norm() <= 1e-12 * f0.norm());
  CHECK((x2 - x0).norm() > lj.cutoff());
}

}  // namespace file_test_energy
