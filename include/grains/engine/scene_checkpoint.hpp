#pragma once
// How a Simulation's checkpoint is written and read (grains/io/checkpoint.hpp; format:
// docs/checkpoint.md): the scene's fields named once by fields(archive), for saving and loading
// alike, then the caller's own (extra(archive)) in the section "caller"; the pieces every scene
// names the same way (its type, the body and sphere arrays, each policy in a section of its own).
// A program that calls Simulation::save_checkpoint or load_checkpoint includes this header (or
// <grains/grains.hpp>); a scene without checkpoints never parses it
// (engine/checkpoint_declarations.hpp).
#include <cstdlib>
#include <filesystem>
#include <string>
#include <typeinfo>
#include <vector>
#if defined(__GNUG__)
#include <cxxabi.h>
#endif

#include <grains/concepts/checkpointable.hpp>
#include <grains/engine/checkpoint_declarations.hpp>
#include <grains/io/checkpoint.hpp>
#include <grains/state/body_arrays.hpp>

namespace grains::detail {

inline std::string type_name(const char* mangled) {
#if defined(__GNUG__)
  int status = 0;
  char* d = abi::__cxa_demangle(mangled, nullptr, nullptr, &status);
  std::string out = status == 0 && d ? d : mangled;
  std::free(d);
  return out;
#else
  return mangled;
#endif
}

/// The scene's type, compared on load: a file from another scene type is refused.
template <class Scene, class Archive>
void checkpoint_scene_type(Archive& a) {
  const std::string scene = type_name(typeid(Scene).name());
  a.param("scene", std::vector<char>(scene.begin(), scene.end()),
          "it was written by another scene type; resume it with the program (particle and policy "
          "types) that wrote it");
}

/// Every body array, every sphere array of doubles, and the spheres' owners, by name.
template <class Archive>
void checkpoint_arrays(Archive& a, BodyArrays& bodies, SphereArrays& spheres) {
  for (std::size_t k = 0; k < BodyArrays::array_names.size(); ++k)
    a.state(BodyArrays::array_names[k], *bodies.arrays()[k]);
  for (std::size_t k = 0; k < SphereArrays::double_array_names.size(); ++k)
    a.state(SphereArrays::double_array_names[k], *spheres.double_arrays()[k]);
  a.state("owner", spheres.owner);
}

template <class>
inline constexpr bool always_false_checkpoint = false;

/// A policy's own fields, in a section named by its type.
template <class Archive, class P>
void checkpoint_policy(Archive& a, P& p) {
  a.section(type_name(typeid(P).name()));
  if constexpr (Checkpointable<P, Archive>) {
    p.checkpoint(a);
  } else {
    static_assert(always_false_checkpoint<P>,
                  "grains::Simulation checkpoints: this policy names no "
                  "fields; give it template <class Archive> void checkpoint(Archive& a) naming its "
                  "parameters (a.param) and its state (a.state), see docs/checkpoint.md");
  }
}

template <class File>
struct SceneFile {
  /// Writes fields(saver) and extra(saver) to `file`, atomically.
  template <class Fields, class Extra>
  static void save(const std::filesystem::path& file, Fields&& fields, Extra& extra) {
    const checkpoint::Saver s = checkpoint::save_all([&](checkpoint::Saver& a) {
      fields(a);
      a.section("caller");
      extra(a);
    });
    checkpoint::write_file(file, s.payload());
  }
  /// Reads fields(loader) and extra(loader) from `file`; refused (CheckpointError) where the file
  /// holds anything else.
  template <class Fields, class Extra>
  static void load(const std::filesystem::path& file, Fields&& fields, Extra& extra) {
    const std::vector<char> payload = checkpoint::read_file(file);
    checkpoint::Loader l(payload, "'" + file.string() + "'");
    fields(l);
    l.section("caller");
    extra(l);
    if (!l.finished())
      l.fail("holds more than this scene type saves: it was written by another scene type");
  }
};

}  // namespace grains::detail
