# Smoke test of examples/triplet_packing: runs the built program on tiny scenes (seconds) and
# checks its outputs, its refusals and its thread independence. Registered where the tools are
# built: the release tree of scripts/test.sh (its sanitizer tree builds no tools), or any tree
# configured with them (a sanitizer tree with -DGRAINS_BUILD_EXAMPLES=ON runs these under ASan).
if(GRAINS_BUILD_TOOLS)
  grains_add_test(test_example_triplet_packing test_triplet_packing.cpp)
  target_compile_definitions(test_example_triplet_packing PRIVATE
    GRAINS_TRIPLET_PACKING="$<TARGET_FILE:triplet_packing>"
    GRAINS_EXAMPLE_WORKDIR="${CMAKE_CURRENT_BINARY_DIR}/triplet_packing_runs"
    GRAINS_VERSION="${PROJECT_VERSION}")
  add_dependencies(test_example_triplet_packing triplet_packing)
  # examples/analyze_packing: a hand-made LAMMPS dump with known phi and z, a triplet_packing run
  # read back, bad input.
  grains_add_test(test_example_analyze_packing test_analyze_packing.cpp)
  target_compile_definitions(test_example_analyze_packing PRIVATE
    GRAINS_TRIPLET_PACKING="$<TARGET_FILE:triplet_packing>"
    GRAINS_ANALYZE_PACKING="$<TARGET_FILE:analyze_packing>"
    GRAINS_EXAMPLE_WORKDIR="${CMAKE_CURRENT_BINARY_DIR}/triplet_packing_runs")
  add_dependencies(test_example_analyze_packing triplet_packing analyze_packing)
  # One folder, one run (docs/reliability.md): locks, --overwrite, checkpoints that know their run,
  # extension, signals on several realizations, runaway inputs.
  grains_add_test(test_example_run_folder test_run_folder.cpp)
  target_compile_definitions(test_example_run_folder PRIVATE
    GRAINS_TRIPLET_PACKING="$<TARGET_FILE:triplet_packing>"
    GRAINS_EXAMPLE_WORKDIR="${CMAKE_CURRENT_BINARY_DIR}/triplet_packing_runs")
  add_dependencies(test_example_run_folder triplet_packing)
  # Eq. 5 as printed (--unclamped): recorded in config.toml and run.txt; refused with restitution
  # damping (the default), exit 2, naming the reason.
  add_test(NAME triplet_packing_unclamped
           COMMAND sh -c "d=${CMAKE_CURRENT_BINARY_DIR}/unclamped && rm -rf $d && $<TARGET_FILE:triplet_packing> --gamma-n 1e-10 --unclamped --cells 2,2,2 --end-time 1e-7 --quiet --out $d > /dev/null && grep -q '^unclamped = true' $d/config.toml && grep -q 'Eq. 5 unclamped' $d/run.txt && { $<TARGET_FILE:triplet_packing> --unclamped --cells 2,2,2 --end-time 1e-7 --quiet --out $d 2>&1 | grep -q 'clamp_normal_force = false'; } && { $<TARGET_FILE:triplet_packing> --unclamped --cells 2,2,2 --end-time 1e-7 --quiet --out $d > /dev/null 2>&1; test $? -eq 2; }")
  # The paper's damping as printed, in the default bed (128 triplets) through its first contacts:
  # a friction loop through the stiff damping's lagged normal force once made a triplet's force
  # double every step here, refused at 0.35 ms as an impact beyond the step (docs/contacts.md,
  # "Stiff damping"). Exit 0 with the solve's counts in run.txt.
  add_test(NAME triplet_packing_stiff_unclamped_bed
           COMMAND sh -c "d=${CMAKE_CURRENT_BINARY_DIR}/stiff_unclamped_bed && rm -rf $d && $<TARGET_FILE:triplet_packing> --gamma-n 5e-4 --stiff-damping --unclamped --end-time 4.5e-4 --output-interval 4.5e-5 --snapshot-interval 0 --quiet --out $d > /dev/null && grep -q '^stiff damping solve (gauss-seidel, tolerance 1e-08, relaxation 1.7 from sweep 8)' $d/run.txt")
  # Conjugate gradients on Eq. 5 as printed, 8 triplets landing (contacts from about 0.1 ms):
  # the solves counted under that name in run.txt.
  add_test(NAME triplet_packing_stiff_conjugate_gradient
           COMMAND sh -c "d=${CMAKE_CURRENT_BINARY_DIR}/stiff_cg && rm -rf $d && $<TARGET_FILE:triplet_packing> --cells 2,2,2 --gamma-n 5e-4 --stiff-damping --unclamped --stiff-solver conjugate-gradient --end-time 3e-4 --output-interval 3e-5 --snapshot-interval 0 --quiet --out $d > /dev/null && grep -q '^stiff damping solve (conjugate-gradient, tolerance 1e-08): [1-9][0-9]* solves' $d/run.txt && grep -q '^stiff-solver = \"conjugate-gradient\"' $d/config.toml")
  add_test(NAME triplet_packing_stiff_gauss_seidel_conjugate_gradient
           COMMAND sh -c "d=${CMAKE_CURRENT_BINARY_DIR}/stiff_gscg && rm -rf $d && $<TARGET_FILE:triplet_packing> --cells 2,2,2 --gamma-n 5e-4 --stiff-damping --unclamped --stiff-solver gauss-seidel-conjugate-gradient --end-time 3e-4 --output-interval 3e-5 --snapshot-interval 0 --quiet --out $d > /dev/null && grep -q '^stiff damping solve (gauss-seidel-conjugate-gradient, tolerance 1e-08): [1-9][0-9]* solves' $d/run.txt && grep -q '^stiff-solver = \"gauss-seidel-conjugate-gradient\"' $d/config.toml")
  add_test(NAME triplet_packing_rejects_gscg_clamped
           COMMAND triplet_packing --cells 2,2,2 --gamma-n 5e-4 --stiff-damping --stiff-solver gauss-seidel-conjugate-gradient --end-time 1e-6)
  set_tests_properties(triplet_packing_rejects_gscg_clamped PROPERTIES
                       PASS_REGULAR_EXPRESSION "solves Eq. 5 as printed only")
  # A whole bed for 4e5 steps: the release run only (label slow; the sanitizer pass runs the stiff
  # damping's unit tests in test_contact).
  set_tests_properties(triplet_packing_stiff_unclamped_bed PROPERTIES LABELS slow)
  # Standard output that cannot be written (a full disk) is an error (exit 1).
  add_test(NAME triplet_packing_stdout_full
           COMMAND sh -c "$<TARGET_FILE:triplet_packing> --cells 2,2,2 --end-time 1e-6 --quiet --overwrite --out ${CMAKE_CURRENT_BINARY_DIR}/stdout_full > /dev/full 2>/dev/null; test $? -eq 1")
  # The flag fuzzer (scripts/fuzz_flags.py; 1200 cases and more seeds in docs/reliability.md) on
  # 150 cases of its own seed: every case exits 0 with finite outputs or 2/3 with one message, in
  # time, with no crash or sanitizer report (in a sanitizer tree that builds the tools).
  find_program(GRAINS_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(GRAINS_PYTHON3)
    add_test(NAME fuzz_flags_150
             COMMAND ${GRAINS_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/fuzz_flags.py --build ${PROJECT_BINARY_DIR}
                     --cases 150 --seed 11 --jobs 1 --timeout 300)
    set_tests_properties(fuzz_flags_150 PROPERTIES TIMEOUT 900)
  endif()
  # Strict --config files for the four tools; collision's --trace targets, full standard
  # outputs, results that are not numbers, inputs beyond double range (docs/reliability.md).
  grains_add_test(test_example_tool_inputs test_config_files.cpp test_tool_outputs.cpp)
  target_compile_definitions(test_example_tool_inputs PRIVATE
    GRAINS_COLLISION="$<TARGET_FILE:collision>"
    GRAINS_ROTATION_TRAJECTORY="$<TARGET_FILE:rotation_trajectory>"
    GRAINS_TRIPLET_PACKING="$<TARGET_FILE:triplet_packing>"
    GRAINS_ANALYZE_PACKING="$<TARGET_FILE:analyze_packing>"
    GRAINS_EXAMPLE_WORKDIR="${CMAKE_CURRENT_BINARY_DIR}/tool_input_runs")
  add_dependencies(test_example_tool_inputs collision rotation_trajectory triplet_packing analyze_packing)
endif()
