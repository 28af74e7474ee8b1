#pragma once
// Contact histories to and from the column layout of ContactLanes::history (the double at byte
// offset o of lane k's History is columns[o / sizeof(double) * n + k]), for tests that call a
// law's lane kernel on hand-made contacts.
#include <array>
#include <bit>
#include <cstddef>
#include <vector>

namespace grains::test {

template <class History>
inline constexpr std::size_t history_fields = sizeof(History) / sizeof(double);

template <class History>
std::vector<double> to_columns(const std::vector<History>& h) {
  constexpr std::size_t fields = history_fields<History>;
  const std::size_t n = h.size();
  std::vector<double> columns(fields * n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto v = std::bit_cast<std::array<double, fields>>(h[i]);
    for (std::size_t f = 0; f < fields; ++f) columns[f * n + i] = v[f];
  }
  return columns;
}

template <class History>
void from_columns(const std::vector<double>& columns, std::vector<History>& h) {
  constexpr std::size_t fields = history_fields<History>;
  const std::size_t n = h.size();
  for (std::size_t i = 0; i < n; ++i) {
    std::array<double, fields> v;
    for (std::size_t f = 0; f < fields; ++f) v[f] = columns[f * n + i];
    h[i] = std::bit_cast<History>(v);
  }
}

}  // namespace grains::test
