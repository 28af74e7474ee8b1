// The lane-wise Hertz-Mindlin kernel against the law one contact at a time, and the simulation's
// lane path against its contact-by-contact path for a law without a lane kernel.
#include <cmath>
#include <grains/boundary/box_walls.hpp>
#include <grains/boundary/gravity.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/neighbor/linked_cells.hpp>
#include <grains/simulation.hpp>
#include <random>
#include <vector>

#include "contact/history_columns.hpp"
#include "grains_test.hpp"
#include "step/particles.hpp"
#include "step/pile.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_contact_lanes {

using namespace grains;

namespace {

using grains_test::close;

/// HertzMindlin seen through force() only: its prepared kernel without the lane kernel.
struct ContactByContact {
  HertzMindlin law;
  using History = HertzMindlin::History;
  struct Kernel {
    HertzMindlin::Prepared k;
    ContactForce force(const ContactPoint& p, History& h, double dt) const {
      return k.force(p, h, dt);
    }
  };
  void validate() const { law.validate(); }
  Kernel prepared() const { return {law.prepared()}; }
  ContactForce force(const ContactPoint& p, History& h, double dt) const {
    return law.force(p, h, dt);
  }
  TimeStepLimit time_step_limit(const ContactScale& s) const { return law.time_step_limit(s); }
};
static_assert(ContactLaw<ContactByContact>);
static_assert(!LaneContactKernel<ContactByContact::Kernel, ContactByContact::History>);
static_assert(LaneContactKernel<HertzMindlin::Prepared, HertzMindlin::History>);

}  // namespace

#if defined(GRAINS_TEST_SIMD_LANES)
// The sanitizer tree's lane test (tests/contact/CMakeLists.txt) must run the vector width, or it
// would sanitize the one-lane path a second time.
TEST_CASE("the lane tests of the sanitizer tree run the SIMD lanes", "[contact][lanes]") {
  REQUIRE(GRAINS_SIMD_TS == 1);
  REQUIRE(simd::width<simd::Double> > 1);
}
#endif

TEST_CASE("simd::select takes a where the mask holds and b elsewhere, lane by lane",
          "[contact][lanes]") {
  // The kernels' only masked blend. Clang 14 with libstdc++ 12's AVX-512 masks once returned b
  // in every lane here (core/simd.hpp).
  using V = simd::Double;
  constexpr std::size_t w = simd::width<V>;
  std::vector<double> x(w), a(w), b(w), out(w);
  for (std::size_t i = 0; i < w; ++i) {
    x[i] = static_cast<double>(i % 3) - 1.0;  // -1, 0, 1, -1, ...: the mask x > 0 holds in some
    a[i] = 100.0 + static_cast<double>(i);
    b[i] = -100.0 - static_cast<double>(i);
  }
  simd::store(out.data(), simd::select(simd::load<V>(x.data()) > V(0.0), simd::load<V>(a.data()),
                                       simd::load<V>(b.data())));
  for (std::size_t i = 0; i < w; ++i) {
    INFO("lane " << i << " of " << w);
    CHECK(out[i] == (x[i] > 0.0 ? a[i] : b[i]));
  }
}

TEST_CASE("the lane kernel gives every contact of a block what force() gives it alone",
          "[contact][lanes]") {
  // 61 contacts (not a multiple of any lane width) through several steps, so that histories of
  // every regime meet the kernel: new contacts, sticking, gross sliding, capped damping, a fast
  // turn of the normal (x >= 1e-5), and overlaps over two decades.
  for (const bool eq5 : {false, true})
    for (const double mu : {0.0, 0.3}) {
      HertzMindlin law{.young_modulus = 1e8, .poisson_ratio = 0.3, .friction = mu};
      if (eq5)
        law.gamma_n = 2e-9;
      else
        law.restitution = 0.5;
      const auto k = law.prepared();
      const std::size_t n = 61;
      const double dt = 1e-9;
      std::mt19937 rng(7);
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      std::vector<HertzMindlin::History> alone(n), lanes(n);
      std::vector<double> d(n);
      for (int step = 0; step < 6; ++step) {
        std::vector<double> nx(n), ny(n), nz(n), r(n), m(n), vx(n), vy(n), vz(n);
        std::vector<double> fx(n), fy(n), fz(n), el(n), dd(n), fd(n);
        for (std::size_t i = 0; i < n; ++i) {
          const Eigen::Vector3d nn = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
          nx[i] = nn.x();
          ny[i] = nn.y();
          nz[i] = nn.z();
          d[i] = 1e-11 * std::pow(100.0, 0.5 * (1.0 + u(rng)));
          r[i] = 1e-7 * (1.5 + u(rng));
          m[i] = 3e-17 * (1.5 + u(rng));
          const double speed = i % 3 == 0 ? 1e-4 : 0.05;  // slow contacts stick, fast ones slide
          vx[i] = speed * u(rng);
          vy[i] = speed * u(rng);
          vz[i] = speed * u(rng);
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
          INFO("eq5 " << eq5 << " mu " << mu << " step " << step << " contact " << i);
          const double fs = f.force.norm();
          REQUIRE(close(fx[i], f.force.x(), 1e-12, fs));
          REQUIRE(close(fy[i], f.force.y(), 1e-12, fs));
          REQUIRE(close(fz[i], f.force.z(), 1e-12, fs));
          const double es = std::abs(f.elastic_energy) + std::abs(f.damping_dissipated) +
                            std::abs(f.friction_dissipated);
          REQUIRE(close(el[i], f.elastic_energy, 1e-12, es));
          REQUIRE(close(dd[i], f.damping_dissipated, 1e-12, es));
          REQUIRE(close(fd[i], f.friction_dissipated, 1e-10, es));
          const double ss = std::hypot(alone[i].dtx, alone[i].dty, alone[i].dtz);
          REQUIRE(close(lanes[i].dtx, alone[i].dtx, 1e-12, ss));
          REQUIRE(close(lanes[i].dty, alone[i].dty, 1e-12, ss));
          REQUIRE(close(lanes[i].dtz, alone[i].dtz, 1e-12, ss));
          REQUIRE(lanes[i].started == alone[i].started);
        }
      }
      // The contacts went through both regimes (else the comparison tested one branch).
      std::size_t sliding = 0, sticking = 0;
      const double slide = mu * (2.0 - 0.3) / (2.0 * (1.0 - 0.3));
      for (std::size_t i = 0; i < n; ++i) {
        const double s = std::hypot(alone[i].dtx, alone[i].dty, alone[i].dtz);
        if (mu > 0.0) (s < slide * d[i] * (1.0 - 1e-9) ? sticking : sliding) += 1;
      }
      if (mu > 0.0) {
        CHECK(sliding > 0);
        CHECK(sticking > 0);
      }
    }
}

TEST_CASE("a bed through the lane kernel follows the contact-by-contact path",
          "[contact][lanes][step]") {
  // 36 paper triplets on a close lattice with random velocities under a strong gravity: they
  // collide at once and pile up on the floor. The same scene with a law that offers only
  // force() (the simulation then calls it per contact).
  using test::PaperTriplet;
  const HertzMindlin law = test::pile_law();
  const Eigen::Vector3d box = test::pile_box(36);
  auto place = [](auto& sim) { test::place_pile(sim, 36); };
  Simulation<PaperTriplet, HertzMindlin, LinkedCells, BoxWalls, Gravity> a{
      law, LinkedCells{}, BoxWalls{.lower = {0, 0, 0}, .upper = box}, Gravity{{0, 0, -2e5}}};
  Simulation<PaperTriplet, ContactByContact, LinkedCells, BoxWalls, Gravity> b{
      ContactByContact{law}, LinkedCells{}, BoxWalls{.lower = {0, 0, 0}, .upper = box},
      Gravity{{0, 0, -2e5}}};
  place(a);
  place(b);
  std::size_t most = 0;
  for (int chunk = 0; chunk < 7; ++chunk) {
    a.run(5000);
    b.run(5000);
    most = std::max(most, a.contact_count());
    REQUIRE(a.contact_count() == b.contact_count());
    REQUIRE(a.wall_contact_count() == b.wall_contact_count());
  }
  CHECK(most >= 15);  // contacts formed (and the walls were reached) while comparing
  CHECK(a.wall_contact_count() > 0);
  // Rounding may differ (vector and scalar code contract multiply-adds differently), and a
  // granular pile amplifies a difference about tenfold every 5000 steps here (measured: 4e-19 m
  // after 2e4 steps, 6e-14 m after 4e4); after 3.5e4 steps it must still be rounding, far below
  // the overlaps (~1e-10 m) that set the forces, which a wrong force would reach within steps.
  double dx = 0.0;
  for (std::size_t i = 0; i < a.body_count(); ++i)
    dx = std::max(dx, (a.bodies().position(i) - b.bodies().position(i)).norm());
  INFO("largest position difference " << dx << " m, at most " << most << " contacts");
  REQUIRE(dx <= 1e-12);
  const EnergyReport ea = a.energy(), eb = b.energy();
  REQUIRE(close(ea.total(), eb.total(), 1e-9, 0.0));
  REQUIRE(close(ea.dissipated(), eb.dissipated(), 1e-9, 0.0));
}

}  // namespace file_test_contact_lanes
