#pragma once
// grains::DefaultRotation: the rotation integrator a scene gets when it does not choose one.
//
// The paper's implicit quaternion leapfrog with the Cayley drift (norm treatment): second order,
// long-run energy error bounded with a conservative torque, and the cheapest of the second-order
// schemes per body-step in bench/bench_rotation.cpp. docs/rotation.md and docs/speed-vs-error.md
// give the measurements behind this choice.
#include <grains/rotation/default_name.hpp>  // grains::DefaultRotation
#include <grains/rotation/implicit_quaternion_leapfrog.hpp>
