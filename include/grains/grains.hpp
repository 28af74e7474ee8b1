#pragma once
// Umbrella header: the simulation, its policies, the particles and shapes. The analysis functors
// and writers have their own umbrella, <grains/analysis.hpp>.
#include <grains/boundary/box_walls.hpp>
#include <grains/boundary/gravity.hpp>
#include <grains/boundary/wall_cohesion.hpp>
#include <grains/concepts.hpp>
#include <grains/contact/hertz_mindlin.hpp>
#include <grains/contact/implicit_damping.hpp>
#include <grains/contact/materials.hpp>
#include <grains/engine/scene_checkpoint.hpp>
#include <grains/longrange/coarse_lennard_jones.hpp>
#include <grains/longrange/shifted_force_lennard_jones.hpp>
#include <grains/neighbor/brute_force.hpp>
#include <grains/neighbor/linked_cells.hpp>
#include <grains/particle/clump.hpp>
#include <grains/particle/mass_properties.hpp>
#include <grains/particle/sphere.hpp>
#include <grains/rotation/default.hpp>
#include <grains/rotation/explicit_euler.hpp>
#include <grains/rotation/fincham_leapfrog.hpp>
#include <grains/rotation/implicit_quaternion_leapfrog.hpp>
#include <grains/rotation/no_squish.hpp>
#include <grains/shapes/sigma2v_triplet.hpp>
#include <grains/simulation.hpp>
