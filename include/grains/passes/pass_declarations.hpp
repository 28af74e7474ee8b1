#pragma once
// The contact passes' names, for the engine's state (engine/scene_state.hpp) to hold them without
// parsing them: a scene without a contact law never reads their definitions, a scene with one gets
// the sphere and wall passes with the law's header (passes/contact_passes.hpp, which every contact
// law's header includes; a law of your own includes it too), and the stiff damping's solve with
// grains::ImplicitDamping (contact/implicit_damping.hpp); the long-range pass with a potential's
// header (passes/long_range_pass.hpp, which grains' potentials include).
namespace grains::detail {

template <class Law>
struct ContactPass;
template <class History>
class WallPass;
template <class>
class BasicStiffDamping;
using StiffDamping = BasicStiffDamping<void>;
template <class Potential>
class LongRangePass;

/// T is a complete type where this is asked (a pass whose header was included).
template <class T>
concept Defined = requires {
  sizeof(T);
};

/// T is defined where a scene that needs it is instantiated, or the scene does not need it. T is
/// asked about only where needed: asking instantiates it (ContactPass<Absent> does not compile,
/// and Clang asks inside a `||` too). And it is asked where the scene is instantiated, not where
/// the engine is parsed: `needed` depends on the scene, so a header included after the engine's
/// still counts (Clang answers a non-dependent Defined<T> at the engine's own line).
template <bool needed, class T>
consteval bool defined_where_needed() {
  if constexpr (needed)
    return Defined<T>;
  else
    return true;
}

}  // namespace grains::detail
