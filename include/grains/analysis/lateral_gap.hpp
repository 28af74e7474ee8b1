#pragma once
// Lateral gaps between a packing and the side walls of its container: for each side wall plane
// (x lo, x hi, y lo, y hi) the distance from the plane to the nearest sphere surface,
//   gap_x_lo = min_i (x_i - r_i) - lo.x,   gap_x_hi = hi.x - max_i (x_i + r_i),   likewise in y,
// and their minimum. Negative where a sphere overlaps the wall. The paper (Ferraz, "Random packing
// dynamics of Σ2v(2π/3)-triplets") explains the low φ of cohesive beds by the space that the
// long-range forces open between the walls and the outermost layers; these gaps measure it
// (docs/analysis.md). O(N), one pass over the spheres.
#include <algorithm>
#include <cstddef>
#include <grains/analysis/array_lengths.hpp>
#include <grains/analysis/region.hpp>
#include <grains/state/body_arrays.hpp>
#include <limits>
#include <string>

namespace grains::analysis {

/// Result of lateral_gaps(): every gap in metres; NaN when there is no sphere.
struct LateralGaps {
  double x_lo = std::numeric_limits<double>::quiet_NaN();  ///< wall x = lo.x to the nearest sphere
                                                           ///< surface [m]
  double x_hi = std::numeric_limits<double>::quiet_NaN();  ///< wall x = hi.x [m]
  double y_lo = std::numeric_limits<double>::quiet_NaN();  ///< wall y = lo.y [m]
  double y_hi = std::numeric_limits<double>::quiet_NaN();  ///< wall y = hi.y [m]
  double min = std::numeric_limits<double>::quiet_NaN();   ///< the smallest of the four [m]
};

/// The gaps between the spheres (x, y, radius read) and the four side walls of `container` (its z
/// range is not read, only validated with the rest of the box).
inline LateralGaps lateral_gaps(const SphereArrays& spheres, const AxisBox& container) {
  constexpr const char* who = "grains::analysis::lateral_gaps";
  container.validate(std::string(who) + ": container");
  require_lengths(who, "SphereArrays", spheres.size(),
                  {{"y", spheres.y.size()}, {"radius", spheres.radius.size()}});
  LateralGaps g;
  if (spheres.size() == 0) return g;
  double x_min = std::numeric_limits<double>::infinity(), y_min = x_min;
  double x_max = -x_min, y_max = -x_min;
  for (std::size_t s = 0; s < spheres.size(); ++s) {
    const double r = spheres.radius[s];
    x_min = std::min(x_min, spheres.x[s] - r);
    x_max = std::max(x_max, spheres.x[s] + r);
    y_min = std::min(y_min, spheres.y[s] - r);
    y_max = std::max(y_max, spheres.y[s] + r);
  }
  g.x_lo = x_min - container.lo.x();
  g.x_hi = container.hi.x() - x_max;
  g.y_lo = y_min - container.lo.y();
  g.y_hi = container.hi.y() - y_max;
  g.min = std::min({g.x_lo, g.x_hi, g.y_lo, g.y_hi});
  return g;
}

}  // namespace grains::analysis
