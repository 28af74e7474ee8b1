// Checkpoints: a run saved, loaded into a newly built Simulation and continued gives the bits of
// the run that never stopped (contacts forming and breaking across the save, walls, Eq. 9, the
// neighbour list's rebuilds, every rotation scheme, another thread count); files that are not
// this scene's, cut off, corrupted or from another format version are refused with a message
// that says what is wrong.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <grains/boundary/box_walls.hpp>
#include <grains/boundary/gravity.hpp>
#include <grains/contact/contact_model.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/contact/materials.hpp>
#include <grains/contact/parts/coulomb_spring.hpp>
#include <grains/contact/parts/hertz.hpp>
#include <grains/contact/parts/restitution.hpp>
#include <grains/core/parallel.hpp>
#include <grains/engine/scene_checkpoint.hpp>
#include <grains/longrange/coarse_lennard_jones.hpp>
#include <grains/neighbor/brute_force.hpp>
#include <grains/neighbor/linked_cells.hpp>
#include <grains/rotation/explicit_euler.hpp>
#include <grains/rotation/fincham_leapfrog.hpp>
#include <grains/rotation/implicit_quaternion_leapfrog.hpp>
#include <grains/rotation/no_squish.hpp>
#include <grains/simulation.hpp>
#include <iterator>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "grains_test.hpp"
#include "step/fingerprint.hpp"
#include "step/pile.hpp"

namespace file_test_checkpoint {

using namespace grains;
using test::PaperTriplet;

namespace {
const HertzMindlin law = test::pile_law();

std::filesystem::path scratch(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "grains_test_checkpoint";
  std::filesystem::create_directories(dir);
  return dir / name;
}

std::vector<char> bytes_of(const std::filesystem::path& f) {
  std::ifstream in(f, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
/// f() throws an E whose message contains `words` (called twice: once per check).
template <class E, class F>
void require_throws(F&& f, const std::string& words) {
  REQUIRE_THROWS_AS(f(), E);
  REQUIRE_THROWS_WITH(f(), grains_test::contains(words));
}
void write_bytes(const std::filesystem::path& f, const std::vector<char>& b) {
  std::ofstream out(f, std::ios::binary);
  out.write(b.data(), static_cast<std::streamsize>(b.size()));
}

/// Runs `make(threads)` for `before` steps, saves, runs `after` more; a second scene from
/// make(threads_after) loads the file and runs `after`: both must agree to the bit, and on the
/// way after the save contacts must have formed and ended and the neighbour list been rebuilt.
template <class Make>
void require_bit_identical_continuation(Make make, std::size_t before, std::size_t after,
                                        int threads_after = 1, const char* name = "run.grains") {
  auto first = make(1);
  first->run(before);
  const auto file = scratch(name);
  first->save_checkpoint(file);
  REQUIRE(!std::filesystem::exists(file.string() + ".tmp"));
  const auto at_save = test::touching(*first);
  const std::size_t rebuilds_at_save = first->rebuild_count();

  auto second = make(threads_after);
  second->load_checkpoint(file);
  REQUIRE(second->step_count() == first->step_count());
  REQUIRE(second->time() == first->time());
  REQUIRE(test::fingerprint(*second) == test::fingerprint(*first));

  std::size_t formed = 0, ended = 0;
  auto seen = at_save;
  for (int k = 0; k < 4; ++k) {
    first->run(after / 4);
    second->run(after / 4);
    REQUIRE(test::fingerprint(*second) == test::fingerprint(*first));
    const auto now = test::touching(*first);
    for (const auto& c : now) formed += seen.count(c) == 0;
    for (const auto& c : seen) ended += now.count(c) == 0;
    seen = now;
  }
  REQUIRE(second->time() == first->time());
  INFO("contacts at the save " << at_save.size() << ", formed after " << formed << ", ended "
                               << ended);
  REQUIRE(at_save.size() > 10);
  REQUIRE(formed > 5);
  REQUIRE(ended > 5);
  REQUIRE(first->rebuild_count() > rebuilds_at_save);
  REQUIRE(first->wall_contact_count() > 0);
}

template <class Rotation, class Neighbors = LinkedCells>
auto pile_maker(int n) {
  return [n](int threads) {
    using S = Simulation<PaperTriplet, HertzMindlin, Rotation, Neighbors, BoxWalls, Gravity>;
    auto s = std::make_unique<S>(law, Rotation{}, Neighbors{},
                                 BoxWalls{.lower = {0, 0, 0}, .upper = test::pile_box(n)},
                                 Gravity{{0, 0, -2e5}});
    if (parallel::available) s->set_threads(threads);
    test::place_jammed(*s, n, test::shuffled_cells(n));
    return s;
  };
}
/// The same policies without particles: what a resumed run builds before it loads.
template <class Rotation>
auto empty_pile(int n, HertzMindlin l = law, Gravity g = Gravity{{0, 0, -2e5}}) {
  using S = Simulation<PaperTriplet, HertzMindlin, Rotation, LinkedCells, BoxWalls, Gravity>;
  return std::make_unique<S>(l, Rotation{}, LinkedCells{},
                             BoxWalls{.lower = {0, 0, 0}, .upper = test::pile_box(n)}, g);
}
}  // namespace

TEST_CASE("a cohesive pile continues bit-identically from its checkpoint",
          "[checkpoint][step][longrange]") {
  using Cohesive =
      Simulation<PaperTriplet, HertzMindlin, CoarseLennardJones, LinkedCells, BoxWalls, Gravity>;
  const int n = 90;
  // The built scene: only what a resumed run needs before it loads (policies and parameters);
  // the particles are placed by the first run only (load_checkpoint refuses a scene that has any).
  auto build = [&] {
    return std::make_unique<Cohesive>(
        law, CoarseLennardJones{.epsilon = 2e-20, .effective_radius = 3.15e-7}, LinkedCells{},
        BoxWalls{.lower = {0, 0, 0}, .upper = test::pile_box(n)}, Gravity{{0, 0, -2e5}});
  };
  bool placed = false;
  auto make = [&](int threads) {
    auto s = build();
    if (parallel::available) s->set_threads(threads);
    if (!placed) test::place_jammed(*s, n, test::shuffled_cells(n));
    placed = true;
    return s;
  };
  // Loaded on 2 threads where there are threads: the thread count is not part of the state.
  require_bit_identical_continuation(make, 500, 4000, 2, "cohesive.grains");
}

TEMPLATE_TEST_CASE("every rotation scheme continues bit-identically from its checkpoint",
                   "[checkpoint][rotation]", ImplicitQuaternionLeapfrog, NoSquish, FinchamLeapfrog,
                   ExplicitEuler) {
  const int n = 45;
  bool placed = false;
  auto full = pile_maker<TestType>(n);
  auto make = [&](int threads) {
    if (placed) {
      auto s = empty_pile<TestType>(n);
      if (parallel::available) s->set_threads(threads);
      return s;
    }
    placed = true;
    return full(threads);
  };
  require_bit_identical_continuation(make, 200, 3000, 1, "rotation.grains");
}

TEST_CASE("a scene without a neighbour list's skin (brute force) continues bit-identically",
          "[checkpoint]") {
  const int n = 45;
  auto full = pile_maker<ImplicitQuaternionLeapfrog, BruteForceNeighbors>(n);
  bool placed = false;
  auto make = [&](int threads) {
    if (!placed) {
      placed = true;
      return full(threads);
    }
    using S = Simulation<PaperTriplet, HertzMindlin, ImplicitQuaternionLeapfrog,
                         BruteForceNeighbors, BoxWalls, Gravity>;
    return std::make_unique<S>(law, ImplicitQuaternionLeapfrog{}, BruteForceNeighbors{},
                               BoxWalls{.lower = {0, 0, 0}, .upper = test::pile_box(n)},
                               Gravity{{0, 0, -2e5}});
  };
  require_bit_identical_continuation(make, 200, 3000, 1, "brute.grains");
}

TEST_CASE("checkpoints that do not fit the scene are refused, and the scene is left as it was",
          "[checkpoint]") {
  const int n = 18;
  auto sim = pile_maker<NoSquish>(n)(1);
  sim->run(200);
  const auto good = scratch("good.grains");
  sim->save_checkpoint(good);
  const std::vector<char> bytes = bytes_of(good);
  REQUIRE(bytes.size() > 1000);

  auto refused = [&](const std::filesystem::path& f, auto&& target, const std::string& words) {
    require_throws<CheckpointError>([&] { target->load_checkpoint(f); }, words);
    REQUIRE(target->body_count() == 0);
    target->load_checkpoint(good);  // still empty, so the good file loads
    REQUIRE(test::fingerprint(*target) == test::fingerprint(*sim));
  };

  SECTION("a changed byte anywhere in the state") {
    for (const std::size_t at : {std::size_t{40}, bytes.size() / 2, bytes.size() - 9}) {
      auto bad = bytes;
      bad[at] ^= 0x10;
      const auto f = scratch("flipped.grains");
      write_bytes(f, bad);
      refused(f, empty_pile<NoSquish>(n), "corrupted");
    }
  }
  SECTION("a cut-off file") {
    for (const std::size_t keep :
         {std::size_t{0}, std::size_t{10}, bytes.size() / 3, bytes.size() - 1}) {
      const auto f = scratch("cut.grains");
      write_bytes(
          f, std::vector<char>(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(keep)));
      refused(f, empty_pile<NoSquish>(n), keep < 24 ? "not a grains checkpoint" : "cut off");
    }
  }
  SECTION("another format version") {
    auto bad = bytes;
    bad[8] = 99;
    const auto f = scratch("version.grains");
    write_bytes(f, bad);
    refused(f, empty_pile<NoSquish>(n), "format version 99");
  }
  SECTION("not a checkpoint, or no file") {
    const auto f = scratch("text.grains");
    std::ofstream(f) << "t,x\n0,1\n";
    refused(f, empty_pile<NoSquish>(n), "not a grains checkpoint");
    refused(scratch("missing.grains"), empty_pile<NoSquish>(n), "cannot open");
  }
  SECTION("other parameters: the field and both values are named") {
    HertzMindlin other = law;
    other.friction = 0.4;
    auto s = empty_pile<NoSquish>(n, other);
    require_throws<CheckpointError>([&] { s->load_checkpoint(good); },
                                    "friction = 0.29999999999999999");
    require_throws<CheckpointError>([&] { s->load_checkpoint(good); },
                                    "this scene has 0.40000000000000002");
    REQUIRE(s->body_count() == 0);
    require_throws<CheckpointError>(
        [&] {
          empty_pile<NoSquish>(n, law, Gravity{{0, 0, -9.81}})->load_checkpoint(good);
        },
        "acceleration = (0, 0, -200000)");
  }
  SECTION("another scene type") {
    // Another rotation scheme, and a scene with one policy more.
    require_throws<CheckpointError>([&] { empty_pile<FinchamLeapfrog>(n)->load_checkpoint(good); },
                                    "NoSquish");
    using WithCohesion = Simulation<PaperTriplet, HertzMindlin, NoSquish, CoarseLennardJones,
                                    LinkedCells, BoxWalls, Gravity>;
    WithCohesion c{law,
                   NoSquish{},
                   CoarseLennardJones{.epsilon = 1e-20, .effective_radius = 3.15e-7},
                   LinkedCells{},
                   BoxWalls{.lower = {0, 0, 0}, .upper = test::pile_box(n)},
                   Gravity{{0, 0, -2e5}}};
    require_throws<CheckpointError>([&] { c.load_checkpoint(good); }, "another scene type");
    REQUIRE(c.body_count() == 0);
  }
  SECTION("a scene that already has particles, or saving before initialize") {
    auto s = pile_maker<NoSquish>(n)(1);
    require_throws<std::logic_error>([&] { s->load_checkpoint(good); }, "no particles");
    require_throws<std::logic_error>([&] { s->save_checkpoint(scratch("early.grains")); },
                                     "initialize");
  }
  SECTION("a folder that cannot be written: a clear error, no file left behind") {
    const auto f = scratch("no_such_dir") / "x.grains";
    require_throws<CheckpointError>([&] { sim->save_checkpoint(f); }, "cannot write");
    REQUIRE(!std::filesystem::exists(f.string() + ".tmp"));
  }
}

TEST_CASE(
    "a contact law assembled from parts continues bit-identically, its parts' parameters compared",
    "[checkpoint][contact]") {
  // Hertz + restitution + a Coulomb-limited linear spring (ContactModel; docs/contacts.md): its
  // parameters and the parts' are written and compared like any policy's.
  using Law = ContactModel<contact::Hertz, contact::Restitution, contact::CoulombSpring>;
  Law parts{{1e8, 0.3}, {0.5}, {0.3}};
  parts.max_overlap_ratio = 10.0;  // the piles' fast impacts (test::pile_law)
  const int n = 45;
  auto build = [&](const Law& l) { return test::pile_scene(l, n); };
  bool placed = false;
  auto make = [&](int threads) {
    auto s = build(parts);
    if (parallel::available) s->set_threads(threads);
    if (!placed) test::place_jammed(*s, n, test::shuffled_cells(n));
    placed = true;
    return s;
  };
  require_bit_identical_continuation(make, 200, 3000, 1, "parts.grains");
  Law other = parts;
  other.tangential.friction = 0.4;
  require_throws<CheckpointError>([&] { build(other)->load_checkpoint(scratch("parts.grains")); },
                                  "friction");
  other = parts;
  other.tangential.stiffness_ratio = 0.5;
  require_throws<CheckpointError>([&] { build(other)->load_checkpoint(scratch("parts.grains")); },
                                  "stiffness_ratio");
}

TEST_CASE("a pile of two materials continues bit-identically, the materials compared",
          "[checkpoint][materials]") {
  // Bodies alternate between two materials, the walls have a third (grains::Materials): the
  // bodies' materials are state, every material's parameters are compared on load.
  HertzMindlin b = law, wall = law;
  b.young_modulus = 3e8;
  b.restitution = 0.7;
  wall.young_modulus = 1e9;
  using Law = Materials<HertzMindlin>;
  Law materials{{law, b, wall}, 2};
  const int n = 45;
  auto build = [&](const Law& l) { return test::pile_scene(l, n); };
  bool placed = false;
  auto make = [&](int threads) {
    auto s = build(materials);
    if (parallel::available) s->set_threads(threads);
    if (!placed) {
      test::place_jammed(*s, n, test::shuffled_cells(n));
      for (int i = 0; i < n; ++i) s->set_material(i, i % 2);
      s->set_time_step(0.5 * s->time_step_limit().max_dt);
    }
    placed = true;
    return s;
  };
  require_bit_identical_continuation(make, 200, 6000, 2, "materials.grains");
  Law other = materials;
  other.materials[1].young_modulus = 3.1e8;
  require_throws<CheckpointError>(
      [&] { build(other)->load_checkpoint(scratch("materials.grains")); },
      "material 1 young_modulus");
  other = materials;
  other.wall_material = 1;
  require_throws<CheckpointError>(
      [&] { build(other)->load_checkpoint(scratch("materials.grains")); }, "wall_material");
  other = materials;
  other.set_pair(0, 1, b);
  require_throws<CheckpointError>(
      [&] { build(other)->load_checkpoint(scratch("materials.grains")); }, "pair_laws");
}

TEST_CASE("a Saver's count is the bytes it saves, and a file written in pieces reads back",
          "[checkpoint]") {
  // save_all counts the records first (Saver::counter) to size the buffer: the count must be
  // the bytes, for every kind of record.
  std::vector<Eigen::Vector3d> points{{1, 2, 3}, {4, 5, 6}};
  std::vector<double> values(1000, 0.25);
  std::optional<double> some = 2.0, none;
  double scalar = 7.0;
  const auto fields = [&](checkpoint::Saver& a) {
    a.section("part");
    a.param("scalar", scalar);
    a.state("points", points);
    a.state("values", values);
    a.state("some", some);
    a.state("none", none);
  };
  checkpoint::Saver count = checkpoint::Saver::counter();
  fields(count);
  CHECK(count.payload().empty());
  const checkpoint::Saver saved = checkpoint::save_all(fields);
  CHECK(count.bytes() == saved.payload().size());
  checkpoint::Saver plain;
  fields(plain);
  CHECK(plain.payload() == saved.payload());
  checkpoint::write_file(scratch("pieces.grains"), saved.payload());
  CHECK(checkpoint::read_file(scratch("pieces.grains")) == saved.payload());
  // The checksum of bytes given in pieces, cut anywhere (empty pieces, pieces shorter than a
  // word), is that of the whole.
  const std::span<const char> bytes(saved.payload().data(), saved.payload().size());
  const std::uint64_t whole = checkpoint::checksum(bytes);
  for (const std::vector<std::size_t>& cuts :
       {std::vector<std::size_t>{0, 3, 3, 5, 17, 64, 65, 1000}, {1, 2, 3, 4, 5, 6, 7, 8, 9}}) {
    checkpoint::Checksum sum;
    std::size_t at = 0;
    for (std::size_t c : cuts) {
      sum.update(bytes.subspan(at, c - at));
      at = c;
    }
    sum.update(bytes.subspan(at));
    CHECK(sum.value() == whole);
  }
  // The checkpoint format's checksum (docs/checkpoint.md), computed here from its definition:
  // FNV-1a over little 8-byte words, the tail zero-padded, then the length. Files written before
  // Checksum existed must still verify.
  const auto fnv_words = [](std::span<const char> b) {
    std::uint64_t h = 0xcbf29ce484222325ull;
    for (std::size_t k = 0; k < b.size(); k += 8) {
      std::uint64_t w = 0;
      std::memcpy(&w, b.data() + k, std::min<std::size_t>(8, b.size() - k));
      h = (h ^ w) * 0x100000001b3ull;
    }
    if (b.size() % 8 == 0) h = h * 0x100000001b3ull;  // the empty tail word (h ^ 0)
    return (h ^ b.size()) * 0x100000001b3ull;
  };
  CHECK(whole == fnv_words(bytes));
  for (std::size_t n = 0; n <= 17; ++n)
    CHECK(checkpoint::checksum(bytes.first(n)) == fnv_words(bytes.first(n)));
  checkpoint::Checksum one;
  one.update(bytes.first(bytes.size() - 1));
  CHECK(one.value() != whole);
}

}  // namespace file_test_checkpoint
