#pragma once
// Compile-time lookup of policies in a pack by the concept they model.
#include <cstddef>
#include <tuple>
#include <type_traits>

namespace grains::detail {

/// Number of types in Ts for which Trait<T>::value holds.
template <template <class> class Trait, class... Ts>
inline constexpr std::size_t count_v = (std::size_t{0} + ... + std::size_t{Trait<Ts>::value});

/// Index of the first T in Ts with Trait<T>::value, or sizeof...(Ts) if none.
template <template <class> class Trait, class... Ts>
consteval std::size_t index_of() {
  constexpr bool hits[] = {Trait<Ts>::value..., false};
  for (std::size_t i = 0; i < sizeof...(Ts); ++i)
    if (hits[i]) return i;
  return sizeof...(Ts);
}

/// The first T in Ts modelling Trait, or Fallback when none does.
template <template <class> class Trait, class Fallback, class... Ts>
struct find_policy {
  static constexpr std::size_t index = index_of<Trait, Ts...>();
  static constexpr bool found = index < sizeof...(Ts);
  using type = typename std::conditional_t<
      found, std::tuple_element<(found ? index : 0), std::tuple<Ts..., Fallback>>,
      std::type_identity<Fallback>>::type;
};

}  // namespace grains::detail
