#pragma once
// Catch2 v2 (Debian 12: single header) and v3 behind one include for grains' tests.
#include <algorithm>
#include <cmath>
#include <string>
#if GRAINS_CATCH_V3
#include <catch2/catch_all.hpp>
#else
#include <catch2/catch.hpp>
#endif

namespace grains_test {
/// Matcher: the exception message (or string) contains `s`.
inline auto contains(const std::string& s) {
#if GRAINS_CATCH_V3
  return Catch::Matchers::ContainsSubstring(s);
#else
  return Catch::Contains(s);
#endif
}
/// |a - b| within rel of the larger magnitude (or of `scale` when both are tiny).
inline bool close(double a, double b, double rel, double scale) {
  return std::abs(a - b) <= rel * std::max({std::abs(a), std::abs(b), scale});
}
}  // namespace grains_test
