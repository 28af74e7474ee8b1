grains_add_example(rolling_sphere main.cpp)
# Its driver instances, compiled once for it and the contact tests
# (examples/common/driver_instances.hpp).
target_link_libraries(rolling_sphere PRIVATE grains_drivers)
