// How a step team splits the bodies among its threads (grains/core/share_plan.hpp): the split
// follows the weights, then the measured times; it always covers every body once, in order, on
// the alignment asked for. (That the split never changes a result is tests/step/test_threads.cpp.)
#include <cstddef>
#include <grains/core/share_plan.hpp>
#include <vector>

#include "grains_test.hpp"

// One namespace per file, so the unity build (CMAKE_UNITY_BUILD) can join the files.
namespace file_test_share_plan {

using grains::parallel::SharePlan;

namespace {
/// bounds() covers [0, n) in order, each boundary on a multiple of align (or n).
void require_cover(const SharePlan& p, std::size_t n, std::size_t threads, std::size_t align) {
  const auto& b = p.bounds();
  REQUIRE(b.size() == threads + 1);
  REQUIRE(b.front() == 0);
  REQUIRE(b.back() == n);
  for (std::size_t t = 0; t + 1 < b.size(); ++t) {
    REQUIRE(b[t] <= b[t + 1]);
    REQUIRE((b[t] % align == 0 || b[t] == n));
  }
}
}  // namespace

TEST_CASE("shares split the weights evenly", "[threads][shares]") {
  SharePlan p;
  p.weigh(1000, [](std::size_t) { return 1; });
  p.plan(2, 1);
  require_cover(p, 1000, 2, 1);
  REQUIRE(p.bounds()[1] == 500);
  // The first 100 bodies weigh 10 each (1000 of 1900): half the weight, 950, is reached at body
  // 95.
  p.weigh(1000, [](std::size_t b) { return b < 100 ? 10 : 1; });
  p.plan(2, 1);
  require_cover(p, 1000, 2, 1);
  REQUIRE(p.bounds()[1] == 95);
  // Three threads on multiples of 64.
  p.weigh(1000, [](std::size_t) { return 1; });
  p.plan(3, 64);
  require_cover(p, 1000, 3, 64);
  REQUIRE(p.bounds()[1] == 320);  // 333 rounds to the nearer multiple of 64
  REQUIRE(p.bounds()[2] == 640);  // 667 likewise
}

TEST_CASE("measured times move the shares to equal predicted costs", "[threads][shares]") {
  SharePlan p;
  p.weigh(1000, [](std::size_t) { return 1; });
  p.plan(2, 1);
  REQUIRE(p.bounds()[1] == 500);
  // Share 0 took three times as long as share 1 for equal weight: cost 3 per body below 500, 1
  // above; total 2000, half of it reached at body 333 (3 x 333 = 999, 3 x 334 = 1002).
  p.measured({3.0, 1.0});
  p.plan(2, 1);
  require_cover(p, 1000, 2, 1);
  REQUIRE(p.bounds()[1] == 333);
  // Measured again under the new shares and found balanced: the split stays.
  p.measured({1.0, 1.0});
  p.plan(2, 1);
  REQUIRE(p.bounds()[1] == 333);
  // New weights on as many bodies keep the measured costs; another body count forgets them.
  p.weigh(1000, [](std::size_t) { return 2; });
  p.plan(2, 1);
  REQUIRE(p.bounds()[1] == 333);
  p.weigh(800, [](std::size_t) { return 1; });
  p.plan(2, 1);
  require_cover(p, 800, 2, 1);
  REQUIRE(p.bounds()[1] == 400);
}

TEST_CASE("shares of tiny or empty scenes stay valid", "[threads][shares]") {
  SharePlan p;
  p.weigh(0, [](std::size_t) { return 1; });
  p.plan(3, 8);
  require_cover(p, 0, 3, 8);
  p.weigh(5, [](std::size_t) { return 1; });
  p.plan(4, 8);
  require_cover(p, 5, 4, 8);
  p.measured({0.0, 0.0, 0.0, 0.0});  // nothing measured: no change
  p.plan(4, 8);
  require_cover(p, 5, 4, 8);
}

}  // namespace file_test_share_plan
