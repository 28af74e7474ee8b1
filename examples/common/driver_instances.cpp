// The explicit instantiation definitions of the driver instances that driver_instances.hpp
// declares: their code, compiled once for the tools and the tests that link grains_drivers.
#define GRAINS_DRIVER_INSTANCE template
#include "driver_instances.hpp"
