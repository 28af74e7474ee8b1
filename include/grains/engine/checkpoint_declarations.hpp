#pragma once
// The checkpoint's names, for the engine's state (engine/scene_state.hpp) to name its fields
// without parsing the checkpoint I/O (std::filesystem, the file format): a scene that saves or
// loads a checkpoint includes <grains/engine/scene_checkpoint.hpp>, which defines them;
// Simulation::save_checkpoint and load_checkpoint refuse to compile without it, naming it.
#include <grains/passes/pass_declarations.hpp>

namespace grains {
struct BodyArrays;
struct SphereArrays;
}  // namespace grains

namespace grains::detail {

/// No fields of the caller's own.
struct NoExtraFields {
  template <class Archive>
  void operator()(Archive&) const {}
};

/// Writes and reads a scene's fields to and from a file named by a File (a path, a string).
template <class File>
struct SceneFile;

template <class Scene, class Archive>
void checkpoint_scene_type(Archive& a);
template <class Archive>
void checkpoint_arrays(Archive& a, BodyArrays& bodies, SphereArrays& spheres);
template <class Archive, class P>
void checkpoint_policy(Archive& a, P& p);

}  // namespace grains::detail
