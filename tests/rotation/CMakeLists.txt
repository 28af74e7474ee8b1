# Rotation integrators: exact answers, convergence order, conservation, hard cases. The exact
# asymmetric top (exact_top.hpp) needs Boost.Math's Jacobi elliptic functions.
find_package(Boost 1.74 QUIET)
if(NOT Boost_FOUND)
  message(STATUS "grains: Boost 1.74 not found (Debian: libboost-dev); test_rotation is skipped")
  return()
endif()
grains_add_test(test_rotation test_rotation_schemes.cpp test_rotation_exact.cpp
                test_rotation_simulation.cpp)
target_link_libraries(test_rotation PRIVATE Boost::headers)
