grains_add_example(collision main.cpp)
# Its driver instances, compiled once for it and the contact tests
# (examples/common/driver_instances.hpp).
target_link_libraries(collision PRIVATE grains_drivers)
