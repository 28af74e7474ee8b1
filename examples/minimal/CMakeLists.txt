# The smallest complete scene (main.cpp): no command-line flags, so no CLI11.
add_executable(minimal main.cpp)
target_link_libraries(minimal PRIVATE grains::grains grains_project_options)

# It runs and its bed behaves: at rest (kinetic energy below 1e-6 of what gravity released),
# phi between 0.45 and 0.65 (the paper's bed of 3000 triplets settles at about 0.55:
# docs/validation.md; one this small, walled, scatters more), and the
# energy balance closed to HertzMindlin's stated tolerance for 30 steps per contact,
# 3 (dt / t_c)^2 = 3.3e-3 (docs/contacts.md), by the dissipation the contacts tallied against the
# energy gravity released.
if(GRAINS_BUILD_TESTS)
  add_test(NAME example_minimal
           COMMAND sh -c "out=$($<TARGET_FILE:minimal>) && printf '%s\\n' \"$out\" && printf '%s\\n' \"$out\" | awk '/^packing fraction/ {phi = $5 + 0; n++} /^gravity released/ {k = $6 + 0; n++} /^energy balance error/ {e = $5 + 0; n++} END {exit !(n == 3 && phi >= 0.45 && phi <= 0.65 && k < 1e-6 && e < 3.3e-3)}'")
endif()
