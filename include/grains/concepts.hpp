#pragma once
// All policy concepts of grains.
#include <grains/concepts/boundary.hpp>
#include <grains/concepts/checkpointable.hpp>
#include <grains/concepts/contact_law.hpp>
#include <grains/concepts/contact_part.hpp>
#include <grains/concepts/damping_solver.hpp>
#include <grains/concepts/field.hpp>
#include <grains/concepts/long_range_potential.hpp>
#include <grains/concepts/neighbor_search.hpp>
#include <grains/concepts/particle_shape.hpp>
#include <grains/concepts/rotation_integrator.hpp>
