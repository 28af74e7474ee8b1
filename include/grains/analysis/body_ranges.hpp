#pragma once
// The spheres of each body as a contiguous range [begin, end) of SphereArrays, checked once.
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace grains::analysis {

struct SphereRange {
  std::size_t begin = 0, end = 0;  ///< spheres [begin, end) of one body
};

/// Range of each body 0 .. n_bodies-1 from the owner array; throws std::invalid_argument when an
/// owner is out of range or a body's spheres are not contiguous. Bodies without spheres get an
/// empty range.
inline std::vector<SphereRange> body_sphere_ranges(std::span<const std::uint32_t> owner,
                                                   std::size_t n_bodies, const char* caller) {
  std::vector<SphereRange> ranges(n_bodies);
  std::vector<char> seen(n_bodies, 0);
  for (std::size_t s = 0; s < owner.size();) {
    const std::size_t b = owner[s];
    if (b >= n_bodies)
      throw std::invalid_argument(std::string(caller) + ": sphere " + std::to_string(s) +
                                  " has owner " + std::to_string(b) + " but there are only " +
                                  std::to_string(n_bodies) + " bodies; fix SphereArrays::owner");
    if (seen[b])
      throw std::invalid_argument(std::string(caller) + ": the spheres of body " +
                                  std::to_string(b) + " are not contiguous (again at sphere " +
                                  std::to_string(s) +
                                  "); store each body's spheres next to each other");
    seen[b] = 1;
    std::size_t e = s;
    while (e < owner.size() && owner[e] == b) ++e;
    ranges[b] = {s, e};
    s = e;
  }
  return ranges;
}

}  // namespace grains::analysis
