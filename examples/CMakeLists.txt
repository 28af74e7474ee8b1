# Examples and user tools: each folder with a CMakeLists.txt is one. The tools read their command
# lines with CLI11 (examples/common/command_line.hpp; found in the top-level CMakeLists.txt, which
# sets GRAINS_BUILD_TOOLS); examples/minimal and the library itself do not need it.
function(grains_add_example name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE grains::grains grains_project_options CLI11::CLI11)
  target_compile_definitions(${name} PRIVATE GRAINS_VERSION="${PROJECT_VERSION}")
endfunction()

file(GLOB grains_example_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS grains_example_dirs)
  get_filename_component(name ${dir} NAME)
  if(NOT GRAINS_BUILD_TOOLS AND NOT name STREQUAL "minimal")
    continue()
  endif()
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
