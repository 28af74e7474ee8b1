// grains::ExactSum (grains/core/exact_sum.hpp): the exact sum of a set of doubles rounded once,
// checked against an independent exact sum (terms that are integer multiples of 2^-60 below 2^40,
// summed exactly as 128-bit integers and converted once), and shown not to depend on the terms'
// order or on how they are split and merged.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <grains/core/exact_sum.hpp>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "grains_test.hpp"

namespace file_test_exact_sum {

using grains::ExactSum;

namespace {
/// n terms k 2^-60 with |k| < 2^100 spread over 40 binades, both signs.
std::vector<double> fixed_point_terms(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> mantissa(0.5, 1.0);
  std::uniform_int_distribution<int> binade(-20, 39);
  std::vector<double> t(n);
  for (double& x : t) {
    const double m = std::ldexp(std::round(std::ldexp(mantissa(rng), 53)), -53);
    x = std::ldexp(m, binade(rng)) * (rng() & 1 ? 1.0 : -1.0);
    x = std::ldexp(std::round(std::ldexp(x, 60)), -60);  // a multiple of 2^-60
  }
  return t;
}
/// Their exact sum, rounded once: the terms as integers of 2^-60 (exact in 128 bits for these
/// sizes), summed, converted to double (GCC's __int128 conversion rounds to nearest) and scaled.
__extension__ using int128 = __int128;  // GCC and Clang on 64-bit targets
double int128_sum(const std::vector<double>& t) {
  int128 s = 0;
  for (double x : t) s += static_cast<int128>(std::ldexp(x, 60));
  return std::ldexp(static_cast<double>(s), -60);
}
bool same_bits(double a, double b) { return std::signbit(a) == std::signbit(b) && a == b; }
double naive_sum(const std::vector<double>& t) {
  double s = 0.0;
  for (double x : t) s += x;
  return s;
}
}  // namespace

TEST_CASE("ExactSum keeps what cancellation loses", "[exact_sum]") {
  ExactSum s;
  for (double x : {1e100, 1.0, -1e100}) s.add(x);
  REQUIRE(s.value() == 1.0);
  REQUIRE(naive_sum({1e100, 1.0, -1e100}) == 0.0);  // the control: plain addition loses the 1

  // 0.1 ten times: the double nearest 10 x fl(0.1), which plain addition misses by an ulp.
  ExactSum tenth;
  for (int i = 0; i < 10; ++i) tenth.add(0.1);
  REQUIRE(tenth.value() == 1.0);
  REQUIRE(naive_sum(std::vector<double>(10, 0.1)) != 1.0);
}

TEST_CASE("ExactSum rounds once, to nearest, ties to even", "[exact_sum]") {
  const double u = std::ldexp(1.0, -53);  // half an ulp of 1
  // Exactly half-way: ties to even (1 is even, 1 + 2u is odd).
  REQUIRE(grains::exact_sum(std::vector<double>{1.0, u}) == 1.0);
  REQUIRE(grains::exact_sum(std::vector<double>{1.0 + 2 * u, u}) == 1.0 + 4 * u);
  // Past half-way by a term far below: rounds up, where adding in turn rounds the tie first.
  const std::vector<double> beyond{1.0, u, std::ldexp(1.0, -110)};
  REQUIRE(grains::exact_sum(beyond) == 1.0 + 2 * u);
  REQUIRE(naive_sum(beyond) == 1.0);
  // ... and short of it: rounds down.
  REQUIRE(grains::exact_sum(std::vector<double>{1.0, u, -std::ldexp(1.0, -110)}) == 1.0);
  // The same from below zero.
  REQUIRE(grains::exact_sum(std::vector<double>{-1.0, -u, -std::ldexp(1.0, -110)}) ==
          -(1.0 + 2 * u));
}

TEST_CASE("ExactSum equals an independent exact sum", "[exact_sum]") {
  for (unsigned seed : {1u, 2u, 3u}) {
    const std::vector<double> t = fixed_point_terms(20000, seed);
    const double exact = int128_sum(t);
    REQUIRE(same_bits(grains::exact_sum(t), exact));
    // The control: the terms are chosen so that plain addition in this order is not exact.
    REQUIRE(naive_sum(t) != exact);
  }
}

TEST_CASE("ExactSum does not depend on order, split or merge order", "[exact_sum]") {
  std::vector<double> t = fixed_point_terms(5000, 7);
  // Terms far outside the fixed-point range too: the expansion spans many binades.
  for (int k = -300; k <= 300; k += 37) t.push_back(std::ldexp(k % 2 ? -1.3 : 1.7, k));
  const double reference = grains::exact_sum(t);
  std::vector<double> control = fixed_point_terms(5000, 7);
  const double control_sum = naive_sum(control);
  bool naive_changed = false;
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    std::shuffle(t.begin(), t.end(), rng);
    REQUIRE(same_bits(grains::exact_sum(t), reference));
    std::shuffle(control.begin(), control.end(), rng);
    naive_changed = naive_changed || naive_sum(control) != control_sum;
    // Split into `parts` contiguous pieces (as threads or ranks would hold them), merged in a
    // shuffled order, also through the partials a rank would send.
    const std::size_t parts = 1 + static_cast<std::size_t>(trial % 7);
    std::vector<ExactSum> piece(parts);
    for (std::size_t i = 0; i < t.size(); ++i) piece[i * parts / t.size()].add(t[i]);
    std::shuffle(piece.begin(), piece.end(), rng);
    ExactSum merged;
    for (const ExactSum& p : piece)
      merged.merge(ExactSum::from_parts(p.partials(), p.non_finite()));
    REQUIRE(same_bits(merged.value(), reference));
  }
  REQUIRE(naive_changed);  // the control: plain addition does depend on the order
}

TEST_CASE("ExactSum's canonical list depends on the exact value alone", "[exact_sum]") {
  std::vector<double> t = fixed_point_terms(3000, 13);
  for (int k = -200; k <= 200; k += 29) t.push_back(std::ldexp(k % 2 ? -1.1 : 1.9, k));
  ExactSum whole;
  for (const double x : t) whole.add(x);
  const std::vector<double> list = whole.canonical();
  // Several terms (the sum spans many binades), each the rest rounded: decreasing in magnitude,
  // each more than twice the next (the rest is at most half an ulp of the one before), no zero.
  REQUIRE(list.size() > 2);
  REQUIRE(same_bits(list[0], whole.value()));
  for (std::size_t k = 1; k < list.size(); ++k) {
    REQUIRE(list[k] != 0.0);
    REQUIRE(std::abs(list[k - 1]) > 2.0 * std::abs(list[k]));
  }
  // The same list from the same terms in other orders and splits (threads, ranks), whose
  // partials differ.
  std::mt19937 rng(3);
  bool partials_differed = false;
  for (int trial = 0; trial < 10; ++trial) {
    std::shuffle(t.begin(), t.end(), rng);
    const std::size_t parts = 1 + static_cast<std::size_t>(trial % 4);
    std::vector<ExactSum> piece(parts);
    for (std::size_t i = 0; i < t.size(); ++i) piece[i * parts / t.size()].add(t[i]);
    ExactSum merged;
    for (const ExactSum& p : piece) merged.merge(p);
    const auto a = merged.partials(), b = whole.partials();
    partials_differed = partials_differed || !std::equal(a.begin(), a.end(), b.begin(), b.end());
    REQUIRE(merged.canonical() == list);
  }
  REQUIRE(partials_differed);  // the control: the expansions themselves differ
  // Read back, the list is the same exact sum: more terms added to it give the same value as
  // added to the original.
  ExactSum back = ExactSum::from_terms(list), original = whole;
  for (const double x : fixed_point_terms(500, 17)) {
    back.add(x);
    original.add(x);
  }
  REQUIRE(same_bits(back.value(), original.value()));
  REQUIRE(back.canonical() == original.canonical());
  // +0 is the empty list; a non-finite sum is its non-finite part alone; clear() empties.
  REQUIRE(ExactSum{}.canonical().empty());
  ExactSum odd = whole;
  odd.add(std::numeric_limits<double>::infinity());
  REQUIRE(odd.canonical() == std::vector<double>{std::numeric_limits<double>::infinity()});
  odd.clear();
  REQUIRE(same_bits(odd.value(), 0.0));
  REQUIRE(odd.canonical().empty());
}

TEST_CASE("ExactSum::add_terms gives add()'s sum in a few passes", "[exact_sum]") {
  // Sets of 0 to 300 terms over 0, 5, 60 or 2000 binades (from the subnormals to 2^1010), with
  // zeros, and now and then an infinity or a NaN: the same value and canonical list as the
  // terms added one by one, and the terms left zero.
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> centre(-1000, 990);
  for (int trial = 0; trial < 4000; ++trial) {
    const std::size_t n = rng() % 301;
    const int spread = std::array<int, 4>{0, 5, 60, 2000}[trial % 4], at = centre(rng);
    std::vector<double> t(n);
    for (double& x : t) {
      const int binade = at + (spread ? static_cast<int>(rng() % spread) - spread / 2 : 0);
      x = rng() % 8 == 0 ? 0.0 : std::ldexp(mantissa(rng), std::clamp(binade, -1074, 1010));
    }
    if (n > 0 && trial % 89 == 0) t[rng() % n] = std::numeric_limits<double>::infinity();
    if (n > 0 && trial % 97 == 0) t[rng() % n] = std::numeric_limits<double>::quiet_NaN();
    ExactSum one_by_one, at_once;
    for (const double x : t) one_by_one.add(x);
    std::vector<double> scratch = t;
    at_once.add_terms(scratch);
    const double want = one_by_one.value(), got = at_once.value();
    INFO("trial " << trial << ", " << n << " terms over " << spread << " binades");
    if (std::isnan(want)) {
      REQUIRE(std::isnan(got));
      continue;
    }
    REQUIRE(same_bits(got, want));
    REQUIRE(at_once.canonical() == one_by_one.canonical());
    if (std::isfinite(want))
      REQUIRE(std::all_of(scratch.begin(), scratch.end(), [](double x) { return x == 0.0; }));
  }
}

TEST_CASE("ExactSum's expansion stays short and its edge cases hold", "[exact_sum]") {
  ExactSum s;
  for (const double x : fixed_point_terms(100000, 5)) s.add(x);
  INFO("partials: " << s.partials().size());
  REQUIRE(s.partials().size() <= 8);
  for (std::size_t k = 1; k < s.partials().size(); ++k)
    REQUIRE(std::abs(s.partials()[k - 1]) < std::abs(s.partials()[k]));

  REQUIRE(same_bits(ExactSum{}.value(), 0.0));
  REQUIRE(same_bits(grains::exact_sum(std::vector<double>{2.5, -2.5}), 0.0));
  const double inf = std::numeric_limits<double>::infinity();
  REQUIRE(grains::exact_sum(std::vector<double>{1.0, inf, 5.0}) == inf);
  REQUIRE(std::isnan(grains::exact_sum(std::vector<double>{inf, 1.0, -inf})));
  REQUIRE(std::isnan(
      grains::exact_sum(std::vector<double>{1.0, std::numeric_limits<double>::quiet_NaN()})));
  const double big = std::numeric_limits<double>::max();
  ExactSum over;
  over.add(big);
  REQUIRE_THROWS_WITH(over.add(big), grains_test::contains("overflowed"));
}

}  // namespace file_test_exact_sum
