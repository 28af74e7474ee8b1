#pragma once
// Checkpointable: what names its fields for a checkpoint (grains/io/checkpoint.hpp,
// docs/checkpoint.md), and Validated: what checks its own parameters.

namespace grains {

/// checkpoint(a) names the object's parameters (a.param) and state (a.state) once, for saving
/// (Archive = checkpoint::Saver) and loading (checkpoint::Loader) alike.
template <class T, class Archive>
concept Checkpointable = requires(T& t, Archive& a) {
  t.checkpoint(a);
};

/// validate() throws, naming the parameter, when the object's parameters are out of range.
template <class T>
concept Validated = requires(const T& t) {
  t.validate();
};

}  // namespace grains
