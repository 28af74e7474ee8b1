grains_add_example(rotation_trajectory main.cpp)
if(GRAINS_BUILD_TESTS)
  # The CSV header and the t = 0 row exactly as documented; a bad flag exits with code 2.
  add_test(NAME rotation_trajectory_csv
           COMMAND rotation_trajectory --scheme iqa --inertia 1,2,3 --omega 0,0,1 --dt 0.01
                   --steps 100 --every 100)
  set_tests_properties(rotation_trajectory_csv PROPERTIES
                       PASS_REGULAR_EXPRESSION "^t,q0,q1,q2,q3,wx,wy,wz,energy\n0,1,0,0,0,0,0,1,1.5\n1,")
  foreach(bad "--scheme;nope" "--inertia;1,0,3" "--dt;-1" "--q0;0,0,0,0" "--q0;1e200,0,0,0"
              "--steps;99999999999999999999999" "--steps;2000000000000")
    list(GET bad 0 flag)
    list(GET bad 1 value)
    string(MAKE_C_IDENTIFIER "${flag}_${value}" id)
    add_test(NAME rotation_trajectory_rejects${id}
             COMMAND sh -c "\"$0\" --scheme iqa --inertia 1,2,3 --omega 0,0,1 --dt 0.01 --steps 1 --every 1 $1 $2; test $? -eq 2"
                     $<TARGET_FILE:rotation_trajectory> ${bad})
  endforeach()
  # Standard output that cannot be written (a full disk) is an error, exit 1.
  add_test(NAME rotation_trajectory_stdout_full
           COMMAND sh -c "\"$0\" --scheme iqa --inertia 1,2,3 --omega 0,0,1 --dt 0.01 --steps 10 --every 1 > /dev/full 2>/dev/null; test $? -eq 1"
                   $<TARGET_FILE:rotation_trajectory>)
endif()
