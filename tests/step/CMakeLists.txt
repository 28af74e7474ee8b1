grains_add_program_test(grains_tests_step test_step test_walls.cpp test_time_step.cpp test_energy.cpp test_body_order.cpp
                test_touch_bound.cpp)
grains_add_program_test(grains_tests_step test_step_bed_long test_bed_long.cpp)
set_tests_properties(test_step_bed_long PROPERTIES LABELS "long;slow")
grains_add_program_test(grains_tests_step test_threads test_threads.cpp)
grains_add_program_test(grains_tests_step test_checkpoint test_checkpoint.cpp)
grains_add_program_test(grains_tests_step test_non_finite test_non_finite.cpp)
