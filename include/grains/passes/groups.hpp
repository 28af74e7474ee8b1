#pragma once
// Grouping list entries by the body that owns them: the bookkeeping every pass of a step uses to
// let each body sum its own pairs in a fixed order (docs/design.md, "Threads").
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace grains::detail {

/// A pair of body indices (i < j in the lists that use it).
struct BodyIndexPair {
  std::uint32_t i;
  std::uint32_t j;
};

/// first[b] .. first[b + 1]: as many entries as owner(k) == b has, counted (first[0] = 0).
template <class Owner>
void count_owners(std::size_t entries, std::size_t owners, Owner owner,
                  std::vector<std::uint32_t>& first) {
  first.assign(owners + 1, 0);
  for (std::size_t k = 0; k < entries; ++k) ++first[owner(k) + 1];
  for (std::size_t b = 0; b < owners; ++b) first[b + 1] += first[b];
}
/// first[b] .. first[b + 1]: the entries of the list owned by b, where owner(k) ascends with k.
template <class Owner>
void runs_of(std::size_t entries, std::size_t owners, Owner owner,
             std::vector<std::uint32_t>& first) {
  for (std::size_t k = 1; k < entries; ++k)
    if (owner(k) < owner(k - 1))
      throw std::logic_error(
          "grains::Simulation: a pair list is not sorted by its first index; each "
          "body's pairs must form one run");
  count_owners(entries, owners, owner, first);
}
/// The entries of a list grouped by owner(k) (counting sort, so ascending within each group):
/// group b is index[first[b] .. first[b + 1]).
template <class Owner>
void group_by(std::size_t entries, std::size_t owners, Owner owner,
              std::vector<std::uint32_t>& first, std::vector<std::uint32_t>& index,
              std::vector<std::uint32_t>& fill) {
  count_owners(entries, owners, owner, first);
  fill.assign(first.begin(), first.end() - 1);
  index.resize(entries);
  for (std::size_t k = 0; k < entries; ++k) index[fill[owner(k)]++] = static_cast<std::uint32_t>(k);
}

}  // namespace grains::detail
