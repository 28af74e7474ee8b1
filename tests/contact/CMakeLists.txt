# The couples, and the couples with grains::Materials and with the implicit damping
# (grains::ImplicitDamping): one unit, which compiles their rolling-sphere scenes once.
grains_add_program_test(grains_tests_contact test_couples test_couples.cpp test_couples_composed.cpp)
grains_add_program_test(grains_tests_contact test_contact test_hertz_mindlin.cpp test_collisions.cpp test_contact_lanes.cpp test_contact_model.cpp
                test_materials.cpp test_stiff_damping.cpp)
# The adhesive normal part (contact::DmtAdhesion) and the clamp of parts that may pull.
grains_add_program_test(grains_tests_contact test_dmt_adhesion test_dmt_adhesion.cpp)

# The collision tool (examples/collision): JSON keys, exit code 2 for bad input, 3 for an unsafe dt
# with the limiting term and a safe step on stderr.
if(GRAINS_BUILD_TOOLS)
  add_test(NAME collision_tool_json COMMAND collision --restitution 0.5 --json)
  set_tests_properties(collision_tool_json PROPERTIES PASS_REGULAR_EXPRESSION
    "\"contact_duration\": 1\\.6[0-9]*e-08.*\"restitution_normal\": 0\\.49[5-9].*\"max_overlap\".*\"energy_error\".*\"dt\".*\"limiting_term\"")
  # Eq. 5 read both ways (docs/contacts.md): clamped e = 0.707, as printed 0.697 (RK4: 0.7082,
  # 0.6990 at 200 steps per contact); --unclamped with restitution damping is refused, exit 2.
  add_test(NAME collision_tool_unclamped
           COMMAND sh -c "$<TARGET_FILE:collision> --gamma-n 1e-9 --json | grep -q '\"restitution_normal\": 0\.70[6-9]' && $<TARGET_FILE:collision> --gamma-n 1e-9 --unclamped --json | grep -q '\"restitution_normal\": 0\.69[6-9]' && $<TARGET_FILE:collision> --gamma-n 1e-9 --unclamped | grep -q 'Eq. 5, unclamped' && { $<TARGET_FILE:collision> --restitution 0.5 --unclamped 2>&1 | grep -q 'clamp_normal_force = false'; } && { $<TARGET_FILE:collision> --restitution 0.5 --unclamped >/dev/null 2>&1; test $? -eq 2; }")
  # The paper's gamma_n = 5e-4 s, implicit (--stiff-damping): runs at the elastic step (the explicit
  # one is refused, collision_tool_unsafe_dt), the impact stopped and creeping (still touching).
  add_test(NAME collision_tool_stiff_damping
           COMMAND sh -c "$<TARGET_FILE:collision> --gamma-n 5e-4 --stiff-damping --radius1 1e-5 --radius2 1e-5 | grep -q 'still touching when stopped' && $<TARGET_FILE:collision> --gamma-n 5e-4 --stiff-damping --radius1 1e-5 --radius2 1e-5 | grep -q 'Eq. 5, implicit' && { $<TARGET_FILE:collision> --restitution 0.5 --stiff-damping 2>&1 | grep -q 'stiff_damping integrates'; }")
  # --end-time and --trace: an over-damped impact (the paper's gamma_n) traced to 1 ms: as printed
  # still touching (its overlap decays as exp(-2t / (3 gamma_n))), clamped it coasts apart (a
  # separating creep needs a pull the clamp forbids); the CSV has its header and a row every 100 steps.
  add_test(NAME collision_tool_trace
           COMMAND sh -c "f=${CMAKE_CURRENT_BINARY_DIR}/trace.csv && $<TARGET_FILE:collision> --gamma-n 5e-4 --stiff-damping --unclamped --radius1 1e-5 --radius2 1e-5 --end-time 1e-3 --trace $f | grep -q 'still touching when stopped' && head -1 $f | grep -qx 't,overlap,vn,fn' && test $(wc -l < $f) -ge 199 && $<TARGET_FILE:collision> --gamma-n 5e-4 --stiff-damping --radius1 1e-5 --radius2 1e-5 --end-time 1e-3 --trace $f | grep -qv 'still touching' && { $<TARGET_FILE:collision> --restitution 0.5 --end-time -1 >/dev/null 2>&1; test $? -eq 2; }")
  add_test(NAME collision_tool_bad_input
           COMMAND sh -c "$<TARGET_FILE:collision> --poisson 0.7 --restitution 0.5 2>&1 | grep -q poisson_ratio && { $<TARGET_FILE:collision> --poisson 0.7 --restitution 0.5; test $? -eq 2; }")
  add_test(NAME collision_tool_unsafe_dt
           COMMAND sh -c "$<TARGET_FILE:collision> --gamma-n 5e-4 --dt 1e-9 2>&1 >/dev/null | grep -q 'damping limit.*use dt <=' && { $<TARGET_FILE:collision> --gamma-n 5e-4 --dt 1e-9 2>/dev/null; test $? -eq 3; }")
  # Impacts beyond Hertz's small-strain limit (default 0.1 R*) are refused with exit 3, naming the
  # overlap and the limit, for 100, 300 and 1000 m/s; accepted when the user raises the limit.
  foreach(speed 100 300 1000)
    add_test(NAME collision_tool_impact_beyond_model_${speed}
             COMMAND sh -c "$<TARGET_FILE:collision> --restitution 0.5 --speed ${speed} 2>&1 >/dev/null | grep -q 'small-strain.*R\\*.*max_overlap_ratio = 0.1' && { $<TARGET_FILE:collision> --restitution 0.5 --speed ${speed} >/dev/null 2>&1; test $? -eq 3; }")
  endforeach()
  # Collisions that would not finish (a tiny --dt, or the paper's stiff gamma_n choosing one) are
  # refused before the first step, exit 2, with the step count.
  add_test(NAME collision_tool_too_many_steps
           COMMAND sh -c "$<TARGET_FILE:collision> --restitution 0.5 --dt 1e-20 2>&1 | grep -q 'steps at dt' && { $<TARGET_FILE:collision> --restitution 0.5 --dt 1e-20 >/dev/null 2>&1; test $? -eq 2; } && { $<TARGET_FILE:collision> --gamma-n 5e-4 >/dev/null 2>&1; test $? -eq 2; }")
  # Inputs whose derived quantities leave double range are refused as inputs, exit 2: a step that
  # underflows to 0 names its limiting physics (was: blamed on set_time_step), a mass that underflows
  # names the radius and density (was: the library's add_particle).
  add_test(NAME collision_tool_inputs_beyond_double
           COMMAND sh -c "$<TARGET_FILE:collision> --restitution 0.5 --young 1e300 2>&1 | grep -q 'largest safe step, set by' && { $<TARGET_FILE:collision> --restitution 0.5 --young 1e300 >/dev/null 2>&1; test $? -eq 2; } && $<TARGET_FILE:collision> --restitution 0.5 --density 1e-300 2>&1 | grep -q 'which a double cannot hold' && { $<TARGET_FILE:collision> --restitution 0.5 --radius1 1e300 >/dev/null 2>&1; test $? -eq 2; }")
  # Standard output that cannot be written (a full disk) is an error, not a silent success.
  add_test(NAME collision_tool_stdout_full
           COMMAND sh -c "$<TARGET_FILE:collision> --restitution 0.5 > /dev/full 2>/dev/null; test $? -eq 1 && $<TARGET_FILE:collision> --restitution 0.5 2>&1 >/dev/full | grep -q 'writing the standard output failed'")
  # --config FILE: the flags from a TOML file give the same JSON as on the command line, and the
  # command line wins over the file (a lower speed, a shorter contact: a different result).
  set(cfg ${CMAKE_CURRENT_BINARY_DIR}/collision_config.toml)
  add_test(NAME collision_tool_config
           COMMAND sh -c "printf 'restitution = 0.7\\nspeed = 0.05\\nangle = 30\\n' > ${cfg} && a=$($<TARGET_FILE:collision> --config ${cfg} --json) && b=$($<TARGET_FILE:collision> --restitution 0.7 --speed 0.05 --angle 30 --json) && test \"$a\" = \"$b\" && c=$($<TARGET_FILE:collision> --config ${cfg} --speed 0.01 --json) && test \"$a\" != \"$c\" && $<TARGET_FILE:collision> --version | grep -q 'collision (grains ${PROJECT_VERSION})'")
  add_test(NAME collision_tool_impact_limit_raised
           COMMAND sh -c "$<TARGET_FILE:collision> --restitution 0.5 --speed 10 --max-overlap-ratio 0.5 | grep -q 'verdict: safe'")
endif()

# The lane tests of test_contact once more with the other lane width:
# - test_contact_lanes_scalar: grains::simd::Double = double (the path of a standard library
#   without std::experimental::simd): one lane at a time must give the same answers;
# - under the sanitizers, whose units run one lane (GRAINS_SANITIZE_SIMD, CMakeLists.txt),
#   test_contact_lanes_simd: the SIMD lanes, so that ASan sees the vector width's loads and stores.
# No precompiled header (it was built with the other width).
if(GRAINS_SANITIZE AND NOT GRAINS_SANITIZE_SIMD)
  add_executable(test_contact_lanes_simd test_contact_lanes.cpp)
  grains_test_settings(test_contact_lanes_simd)
  set_target_properties(test_contact_lanes_simd PROPERTIES GRAINS_SIMD_LANES ON)
  target_compile_definitions(test_contact_lanes_simd PRIVATE GRAINS_TEST_SIMD_LANES)
  add_test(NAME test_contact_lanes_simd COMMAND test_contact_lanes_simd)
  # Its cost for the order of the sanitizer run (longest first: scripts/test.sh orders it by the
  # release run's times, where this test does not exist): about 10 s there, among the longest.
  set_tests_properties(test_contact_lanes_simd PROPERTIES COST 10)
else()
  add_executable(test_contact_lanes_scalar test_contact_lanes.cpp)
  grains_test_settings(test_contact_lanes_scalar)
  target_compile_definitions(test_contact_lanes_scalar PRIVATE GRAINS_NO_SIMD)
  add_test(NAME test_contact_lanes_scalar COMMAND test_contact_lanes_scalar)
endif()

# The rolling_sphere tool (examples/rolling_sphere): the JSON fields with the rolling distance of
# the defaults (v0 = 0.1 m/s, mu_r = 0.05: 7 v0^2 / (10 mu_r g) = 0.014271 m), and one clear error,
# exit 2, for a model that does not exist, a bad coefficient and a rolling that never stops.
if(GRAINS_BUILD_TOOLS)
  add_test(NAME rolling_sphere_tool_json COMMAND rolling_sphere --json)
  set_tests_properties(rolling_sphere_tool_json PROPERTIES PASS_REGULAR_EXPRESSION
    "\"distance\": 0\\.01427[0-9]*, \"stop_time\": 0\\.28[0-9]*, \"energy_error\": [-0-9.e]*, \"gravity\": 9\\.81")
  add_test(NAME rolling_sphere_tool_spring_dashpot
           COMMAND sh -c "$<TARGET_FILE:rolling_sphere> --rolling-model spring-dashpot --speed 0.05 --rolling-friction 0.1 | grep -q 'ratio 0\\.99[5-9]\\|ratio 1\\.00'")
  add_test(NAME rolling_sphere_tool_bad_input
           COMMAND sh -c "$<TARGET_FILE:rolling_sphere> --rolling-model rolls 2>&1 | grep -q 'give none, constant-torque or spring-dashpot' && { $<TARGET_FILE:rolling_sphere> --rolling-model rolls >/dev/null 2>&1; test $? -eq 2; } && { $<TARGET_FILE:rolling_sphere> --rolling-friction -1 >/dev/null 2>&1; test $? -eq 2; } && $<TARGET_FILE:rolling_sphere> --rolling-model none 2>&1 | grep -q 'give --end-time' && { $<TARGET_FILE:rolling_sphere> --radius 0 >/dev/null 2>&1; test $? -eq 2; }")
endif()
