grains_add_program_test(grains_tests_core test_analysis test_packing_fraction.cpp test_coordination.cpp test_radial_distribution.cpp
                test_bond_orientational.cpp test_force_energy.cpp test_external_packing.cpp
                test_definitions.cpp)
