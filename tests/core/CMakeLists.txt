grains_add_program_test(grains_tests_core test_core test_concepts.cpp test_free_flight.cpp test_composition.cpp test_share_plan.cpp
                test_exact_sum.cpp test_decomposition.cpp)
