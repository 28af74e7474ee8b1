#pragma once
// The analysis functors read user-filled arrays (docs/analysis.md, "What each functor reads"):
// each checks that every array it reads has one entry per element before reading any.
#include <cstddef>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <utility>

namespace grains::analysis {

/// Throws std::invalid_argument unless each named array has n entries; `what` names the struct
/// (e.g. "BodyArrays", whose size() is x.size()).
inline void require_lengths(const char* who, const char* what, std::size_t n,
                            std::initializer_list<std::pair<const char*, std::size_t>> arrays) {
  for (const auto& [name, size] : arrays)
    if (size != n)
      throw std::invalid_argument(
          std::string(who) + ": " + what + "::" + name + " has " + std::to_string(size) +
          " entries, x has " + std::to_string(n) +
          "; fill every array this functor "
          "reads with one entry each (docs/analysis.md, \"What each functor reads\")");
}

}  // namespace grains::analysis
