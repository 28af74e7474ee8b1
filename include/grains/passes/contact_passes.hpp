#pragma once
// The passes a scene with a contact law runs: the sphere contacts and the sphere-wall contacts (the
// stiff damping's implicit solve comes with grains::ImplicitDamping, contact/implicit_damping.hpp).
// Every contact law's header includes this one (a law of your own includes it beside
// concepts/contact_law.hpp), so that a scene without contacts never parses them (docs/building.md,
// "Compile time").
#include <grains/passes/contact_pass.hpp>
#include <grains/passes/wall_pass.hpp>
