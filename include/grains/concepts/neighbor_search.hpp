#pragma once
// NeighborSearch: Verlet lists of candidate pairs, of primary spheres (contacts) and, for the
// long-range potential, of body centres of mass.
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <grains/state/body_arrays.hpp>
#include <span>

namespace grains {

/// One candidate pair of indices, i < j.
struct IndexPair {
  std::uint32_t i;
  std::uint32_t j;
  friend bool operator==(const IndexPair&, const IndexPair&) = default;
};

/// Two primary spheres (indices into SphereArrays) of different owners, i < j.
using SpherePair = IndexPair;
/// Two bodies (indices into BodyArrays), i < j.
using BodyPair = IndexPair;

/// The sphere list of a neighbour search.
///  - rebuild(s, gap): lists every pair i < j of spheres of different owners with
///    |x_i - x_j| < r_i + r_j + gap + skin, sorted by (i, j) (contact history is carried across
///    rebuilds by merging two sorted lists). gap >= 0 [m] is a surface gap beyond contact: 0 for
///    the contact law, e.g. 0.15 µm for the paper's coordination number.
///  - needs_rebuild(s): true once some sphere has moved more than half the skin since the last
///    rebuild (or the sphere count changed). While it is false, every pair with
///    |x_i - x_j| < r_i + r_j + gap is in pairs() (the Verlet guarantee).
template <class N>
concept NeighborSearch = requires(N& n, const N& cn, const SphereArrays& s, double gap) {
  { n.rebuild(s, gap) } -> std::same_as<void>;
  {
    cn.needs_rebuild(s)
    } -> std::same_as<bool>;  // optional: needs_rebuild(s, first, last), one share
  { cn.pairs() } -> std::convertible_to<std::span<const SpherePair>>;
};

/// A neighbour search that also keeps a body-pair list for a long-range potential between centres
/// of mass (BodyArrays x, y, z): rebuild_bodies(b, cutoff) lists every pair with
/// |X_i - X_j| < cutoff + body skin, sorted by (i, j); bodies_need_rebuild(b) and the guarantee as
/// for spheres, with the body skin. A scene without a long-range potential never calls these.
template <class N>
concept BodyNeighborSearch = NeighborSearch<N> &&
    requires(N& n, const N& cn, const BodyArrays& b, double cutoff) {
  { n.rebuild_bodies(b, cutoff) } -> std::same_as<void>;
  { cn.bodies_need_rebuild(b) } -> std::same_as<bool>;
  { cn.body_pairs() } -> std::convertible_to<std::span<const BodyPair>>;
};

/// A neighbour search whose sphere list reaches `skin()` [m] beyond contact: the walls' candidate
/// lists take the same skin (without one, every sphere is a candidate of every plane).
template <class N>
concept SkinnedNeighborSearch = NeighborSearch<N> && requires(const N& n) {
  { n.skin() } -> std::convertible_to<double>;
};

/// A neighbour search that tests spheres [first, last) alone against its skin
/// (needs_rebuild(s, first, last)): each thread of a step tests its own share.
template <class N>
concept ShareCheckedNeighborSearch = NeighborSearch<N> &&
    requires(const N& n, const SphereArrays& s, std::size_t first, std::size_t last) {
  { n.needs_rebuild(s, first, last) } -> std::convertible_to<bool>;
};

/// A neighbour search that builds its lists on set_threads(threads) threads.
template <class N>
concept ThreadedNeighborSearch = NeighborSearch<N> && requires(N& n, int threads) {
  n.set_threads(threads);
};

}  // namespace grains
