grains_add_program_test(grains_tests_core test_io test_csv.cpp test_safe_output.cpp test_vtu.cpp)

# Snapshots and plots are checked by Python: ElementTree parses the VTU/PVD files; the plot
# script draws the paper's figures from synthetic CSVs. /usr/bin/python3 only (Debian's
# python3-matplotlib lives there), never a virtual environment that may lack it.
find_program(GRAINS_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
add_executable(io_vtu_sample vtu_sample.cpp)
target_link_libraries(io_vtu_sample PRIVATE grains::grains grains_project_options)
add_executable(io_sample_outputs sample_outputs.cpp)
target_link_libraries(io_sample_outputs PRIVATE grains::grains grains_project_options)
if(GRAINS_PYTHON3)
  set(vtu_dir ${CMAKE_CURRENT_BINARY_DIR}/vtu_sample)
  add_test(NAME io_vtu_write COMMAND io_vtu_sample ${vtu_dir})
  set_tests_properties(io_vtu_write PROPERTIES FIXTURES_SETUP grains_vtu_sample)
  add_test(NAME io_vtu_parse COMMAND ${GRAINS_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_vtu.py ${vtu_dir})
  set_tests_properties(io_vtu_parse PROPERTIES FIXTURES_REQUIRED grains_vtu_sample)

  set(plot_dir ${CMAKE_CURRENT_BINARY_DIR}/plot_sample)
  add_test(NAME io_plot_inputs COMMAND io_sample_outputs ${plot_dir})
  set_tests_properties(io_plot_inputs PROPERTIES FIXTURES_SETUP grains_plot_sample)
  add_test(NAME io_plot_figures
           COMMAND ${GRAINS_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_plots.py
                   ${PROJECT_SOURCE_DIR}/examples/triplet_packing/plot_figures.py ${plot_dir})
  set_tests_properties(io_plot_figures PROPERTIES FIXTURES_REQUIRED grains_plot_sample SKIP_RETURN_CODE 77
                                                  ENVIRONMENT "MPLBACKEND=Agg;MPLCONFIGDIR=${CMAKE_CURRENT_BINARY_DIR}/mplconfig")
else()
  message(STATUS "grains: /usr/bin/python3 not found; the VTU and plot checks are not registered")
endif()
