#pragma once
// Eq. 9 of the paper written out independently of grains::CoarseLennardJones, for the tests.
#include <cmath>

namespace grains_test {

/// F = m 24 eps / sigma [2 (sigma/r)^13 - (sigma/r)^7] in 2 R < r < 3 R, else 0 [N].
inline double eq9(double r, double m, double eps, double R) {
  const double sigma = std::pow(2.0, -5.0 / 6.0) * R;
  if (!(r > 2.0 * R && r < 3.0 * R)) return 0.0;
  return m * 24.0 * eps / sigma * (2.0 * std::pow(sigma / r, 13) - std::pow(sigma / r, 7));
}

}  // namespace grains_test
