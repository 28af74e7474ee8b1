#pragma once
// The name of the default rotation scheme, for the engine (engine/policy_roles.hpp) to hold it
// without parsing it: a scene of isotropic particles never turns with it, and one of anisotropic
// particles that names no scheme gets its definition with <grains/rotation/default.hpp> (which
// particle/clump.hpp includes), or is refused at compile time with that include named.
namespace grains {

struct ImplicitQuaternionLeapfrog;
/// The rotation scheme of anisotropic particles in a scene that names none.
using DefaultRotation = ImplicitQuaternionLeapfrog;

}  // namespace grains
