# Examples and user tools: each folder with a CMakeLists.txt is one. The tools read their command
# lines with CLI11 (examples/common/command_line.hpp); the library itself does not need it.
find_package(CLI11 2.1 CONFIG QUIET)
if(NOT CLI11_FOUND)
  message(FATAL_ERROR "grains' tools (GRAINS_BUILD_EXAMPLES) need CLI11 2.1 or later for their command lines: "
                      "install it (Debian: apt-get install libcli11-dev; or scripts/install-deps.sh), or "
                      "configure with -DGRAINS_BUILD_EXAMPLES=OFF")
endif()

function(grains_add_example name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE grains::grains grains_project_options CLI11::CLI11)
  target_compile_definitions(${name} PRIVATE GRAINS_VERSION="${PROJECT_VERSION}")
endfunction()

file(GLOB grains_example_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS grains_example_dirs)
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
