#pragma once
// Body order: the library stores bodies (and their primary spheres) along a space-filling curve,
// so that bodies close in space are close in memory and the contact pass's gathers and scatters
// hit cache lines they share with the previous contacts. Users never see the permutation:
// Simulation maps every index it hands out or takes back (docs/performance.md, "Locality").
//
// The curve is the Morton (Z-order) curve of the body centres, quantised to 2^21 cells per axis
// of their bounding box: a key is the bits of the three cell indices interleaved. Sorting by the
// key is a stable sort (a radix sort, byte by byte), so equal keys keep the order they were added
// in, and the order depends only on the positions (never on threads or timing).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/core/aligned_vector.hpp>
#include <grains/state/body_arrays.hpp>
#include <numeric>
#include <vector>

namespace grains {

/// How Simulation orders bodies in memory (never visible through its API).
enum class BodyOrder {
  space_filling,  ///< along the Morton curve of the centres, sorted at initialize() (default)
  as_added,       ///< in the order add_particle() gave them
};

namespace detail {

/// The bits of v (< 2^21) spread to every third bit.
constexpr std::uint64_t spread_bits_3(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

/// Morton key of cell (a, b, c), each < 2^21.
constexpr std::uint64_t morton_key(std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  return spread_bits_3(a) | spread_bits_3(b) << 1 | spread_bits_3(c) << 2;
}

/// `order` sorted stably by key[order[k]]: a least-significant-digit radix sort, each pass a
/// stable counting sort by one byte of the key (a pass where every element has the same byte
/// changes nothing and is skipped). The permutation is the one std::stable_sort gives.
inline void stable_sort_by_key(std::vector<std::uint32_t>& order,
                               const std::vector<std::uint64_t>& key) {
  std::vector<std::uint32_t> sorted(order.size());
  for (unsigned shift = 0; shift < 64; shift += 8) {
    std::size_t start[257] = {};  // [byte + 1] elements with that byte, then where they start
    for (const std::uint32_t i : order) ++start[((key[i] >> shift) & 0xff) + 1];
    if (std::find(start + 1, start + 257, order.size()) != start + 257) continue;
    for (std::size_t d = 1; d < 257; ++d) start[d] += start[d - 1];
    for (const std::uint32_t i : order) sorted[start[(key[i] >> shift) & 0xff]++] = i;
    order.swap(sorted);
  }
}

}  // namespace detail

/// order[k] = the body that goes to place k: the bodies sorted along the Morton curve of (x, y, z).
inline std::vector<std::uint32_t> space_filling_order(const BodyArrays& b) {
  const std::size_t n = b.size();
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), std::uint32_t{0});
  if (n < 2) return order;
  const double* c[3] = {b.x.data(), b.y.data(), b.z.data()};
  double lo[3], scale[3];
  constexpr double cells = 2097151.0;  // 2^21 - 1
  for (int a = 0; a < 3; ++a) {
    const auto [mn, mx] = std::minmax_element(c[a], c[a] + n);
    lo[a] = *mn;
    scale[a] = *mx > *mn ? cells / (*mx - *mn) : 0.0;
  }
  std::vector<std::uint64_t> key(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t q[3];
    for (int a = 0; a < 3; ++a)
      q[a] =
          static_cast<std::uint64_t>(std::min(cells, std::max(0.0, (c[a][i] - lo[a]) * scale[a])));
    key[i] = detail::morton_key(q[0], q[1], q[2]);
  }
  detail::stable_sort_by_key(order, key);
  return order;
}

/// out[k * block + m] = in[order[k] * block + m]: place k gets the block of element order[k].
/// Not inlined (nor scatter_blocks): a copy of each array's loop in every caller would cost
/// compile time and save nothing (set-up and output paths).
template <class T>
[[gnu::noinline]] void gather_blocks(const AlignedVector<T>& in, AlignedVector<T>& out,
                                     const std::vector<std::uint32_t>& order, std::size_t block) {
  out.resize(in.size());
  for (std::size_t k = 0; k < order.size(); ++k)
    for (std::size_t m = 0; m < block; ++m) out[k * block + m] = in[order[k] * block + m];
}
/// out[order[k] * block + m] = in[k * block + m]: the inverse of gather_blocks.
template <class T>
[[gnu::noinline]] void scatter_blocks(const AlignedVector<T>& in, AlignedVector<T>& out,
                                      const std::vector<std::uint32_t>& order, std::size_t block) {
  out.resize(in.size());
  for (std::size_t k = 0; k < order.size(); ++k)
    for (std::size_t m = 0; m < block; ++m) out[order[k] * block + m] = in[k * block + m];
}

/// Bodies and their spheres (spheres_per_body each, contiguous) moved so that place k holds body
/// order[k]; sphere owners renumbered.
inline void reorder_bodies(BodyArrays& b, SphereArrays& s, const std::vector<std::uint32_t>& order,
                           std::size_t spheres_per_body) {
  AlignedVector<double> tmp;
  b.for_each_array([&](AlignedVector<double>& a) {
    gather_blocks(a, tmp, order, 1);
    a.swap(tmp);
  });
  s.for_each_double_array([&](AlignedVector<double>& a) {
    gather_blocks(a, tmp, order, spheres_per_body);
    a.swap(tmp);
  });
  for (std::size_t k = 0; k < order.size(); ++k)
    for (std::size_t m = 0; m < spheres_per_body; ++m)
      s.owner[k * spheres_per_body + m] = static_cast<std::uint32_t>(k);
}

/// The arrays as the user numbered them (body order[k] is at place k of the stored ones).
inline void user_order(const BodyArrays& b, const SphereArrays& s,
                       const std::vector<std::uint32_t>& order, std::size_t spheres_per_body,
                       BodyArrays& ub, SphereArrays& us) {
  ub.resize(b.size());
  us.resize(s.size());
  auto ib = b.arrays();
  auto ob = ub.arrays();
  for (std::size_t a = 0; a < ib.size(); ++a) scatter_blocks(*ib[a], *ob[a], order, 1);
  auto is = s.double_arrays();
  auto os = us.double_arrays();
  for (std::size_t a = 0; a < is.size(); ++a)
    scatter_blocks(*is[a], *os[a], order, spheres_per_body);
  for (std::size_t k = 0; k < order.size(); ++k)
    for (std::size_t m = 0; m < spheres_per_body; ++m)
      us.owner[order[k] * spheres_per_body + m] = order[k];
}

}  // namespace grains
