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

/// No contact law, or a law whose contact passes were included. The pass is named only where
/// the scene has a law: naming ContactPass<Absent> would instantiate it (Clang does so inside a
/// `||`), and it has no history type.
template <bool has_law, class Law>
consteval bool contact_passes_included() {
  if constexpr (has_law)
    return Defined<ContactPass<Law>>;
  else
    return true;
}

}  // namespace grains::detail
