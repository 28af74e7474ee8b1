#pragma once
// The contact passes' names, for the engine's state (engine/scene_state.hpp) to hold them without
// parsing them: a scene without a contact law never reads their definitions, a scene with one gets
// them with the law's header (passes/contact_passes.hpp, which every contact law's header
// includes; a law of your own includes it too).
namespace grains::detail {

template <class Law>
struct ContactPass;
template <class History>
class WallPass;
template <class>
class BasicStiffDamping;
using StiffDamping = BasicStiffDamping<void>;

/// T is a complete type where this is asked (a pass whose header was included).
template <class T>
concept Defined = requires {
  sizeof(T);
};

}  // namespace grains::detail
