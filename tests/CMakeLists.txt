# grains test suite: Catch2 v3 where installed, else Debian 12's Catch2 2.13 (single header).
# Without either, the unit and physics tests (the areas below) are skipped; the header,
# must-not-compile, consumer and example-program tests need no Catch2 and remain.
find_package(Catch2 3 CONFIG QUIET)
if(Catch2_FOUND)
  set(GRAINS_CATCH_MAIN Catch2::Catch2WithMain)
  set(GRAINS_CATCH_V3 1)
else()
  find_package(Catch2 2.13 CONFIG QUIET)
  if(Catch2_FOUND)
    # Catch2's runner is not grains code: compiled at -O1 without debug information or sanitizer
    # instrumentation in every build (the test executables still link the sanitizer runtime), it
    # is the costliest unit of the sanitizer build no more (docs/building.md, "The test suite").
    add_library(grains_catch_main OBJECT catch_main.cpp)
    target_link_libraries(grains_catch_main PUBLIC Catch2::Catch2 PRIVATE grains_project_warnings)
    target_compile_options(grains_catch_main PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-O1 -g0>)
    target_compile_features(grains_catch_main PUBLIC cxx_std_20)
    set(GRAINS_CATCH_MAIN grains_catch_main)
    set(GRAINS_CATCH_V3 0)
  else()
    message(STATUS "grains: Catch2 (2.13 or 3) not found (Debian: catch2); the unit and physics "
                   "tests are skipped")
  endif()
endif()

# Catch2 and Eigen are parsed once for all tests: one precompiled header, reused by every test
# target (same flags by construction), which roughly halves the suite's build time on 2 cores.
option(GRAINS_TEST_PCH "Precompile Catch2 and Eigen for the tests" ON)
if(NOT Catch2_FOUND)
  set(GRAINS_TEST_PCH OFF)
endif()
function(grains_test_settings target)
  target_link_libraries(${target} PRIVATE grains::grains grains_project_options ${GRAINS_CATCH_MAIN})
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${target} PRIVATE GRAINS_CATCH_V3=${GRAINS_CATCH_V3})
endfunction()
if(GRAINS_TEST_PCH)
  add_library(grains_test_pch OBJECT pch_anchor.cpp)
  grains_test_settings(grains_test_pch)
  target_precompile_headers(grains_test_pch PRIVATE
    <Eigen/Core> <Eigen/Geometry> <Eigen/Eigenvalues> [["grains_test.hpp"]])
endif()

# A test target's sources compile as one translation unit (a unity build): they instantiate the
# same Simulation types, which one unit compiles once (the five multi-file targets: 143 s of CPU
# against 285 s, release, 2026-12-21; docs/performance.md). Each test file keeps its names in its
# own namespace for this.
option(GRAINS_TEST_UNITY "Compile each test target's sources as one unity translation unit" ON)

# grains_add_test_program(<target> <source>...): a Catch2 executable, one unity unit.
function(grains_add_test_program target)
  add_executable(${target} ${ARGN})
  grains_test_settings(${target})
  set_target_properties(${target} PROPERTIES UNITY_BUILD ${GRAINS_TEST_UNITY}
                                             UNITY_BUILD_BATCH_SIZE 0)
  if(GRAINS_TEST_PCH)
    target_precompile_headers(${target} REUSE_FROM grains_test_pch)
  endif()
endfunction()

# grains_add_test(<name> <source>...): one Catch2 executable, registered as one CTest test.
function(grains_add_test name)
  grains_add_test_program(${name} ${ARGN})
  add_test(NAME ${name} COMMAND ${name})
  # Tests run side by side (ctest -j): each runs its simulations on one thread unless it asks
  # for more (test_threads does).
  set_tests_properties(${name} PROPERTIES ENVIRONMENT OMP_NUM_THREADS=1)
endfunction()

# The tests of the library's areas compile into three shared programs, each one unity unit:
# grains_tests_contact (contact laws, couples, adhesion, long range), grains_tests_step (the step,
# threads, checkpoints, non-finite input) and grains_tests_core (core, analysis, I/O, neighbour
# search, particles). A unit parses grains, Catch2's macros and the test helpers once and compiles
# the passes and kernels of the scene types its tests share once, where one program per test
# paid both per test (docs/building.md, "The test suite"). Each test file keeps its names in its
# own namespace for this.
# grains_add_program_test(<program> <name> <source>...): the CTest test <name> runs the test cases
# of <source>... in <program> (Catch2's file-name tags, `-# [#<file stem>]~[.],...`): the cases,
# assertions and environment a program of its own would run, its hidden cases ([.]) left out as
# such a program leaves them out. Cases tagged [slow] (a whole scene run to its physical end: a
# pour come to rest, a pile on three thread counts) run as the test <name>_slow instead, labelled
# slow as the whole-bed tests are: the release run runs them, the sanitizer run leaves them out
# (the code they run is in the cases that stay; docs/building.md, "The test suite").
set(grains_test_programs grains_tests_contact grains_tests_step grains_tests_core)
if(Catch2_FOUND)
  foreach(program IN LISTS grains_test_programs)
    grains_add_test_program(${program})
  endforeach()
endif()
function(grains_add_program_test program name)
  if(NOT program IN_LIST grains_test_programs)
    message(FATAL_ERROR "grains_add_program_test: ${program} is not one of ${grains_test_programs}")
  endif()
  set(tags)
  set(slow_tags)
  foreach(src IN LISTS ARGN)
    target_sources(${program} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/${src})
    get_filename_component(stem ${src} NAME_WE)
    list(APPEND tags "[#${stem}]~[.]~[slow]")
    file(READ ${CMAKE_CURRENT_SOURCE_DIR}/${src} text)
    string(FIND "${text}" "[slow]" slow_at)
    if(NOT slow_at EQUAL -1)
      list(APPEND slow_tags "[#${stem}][slow]~[.]")
    endif()
  endforeach()
  list(JOIN tags "," spec)
  add_test(NAME ${name} COMMAND ${program} "-#" "${spec}")
  set_tests_properties(${name} PROPERTIES ENVIRONMENT OMP_NUM_THREADS=1)
  if(slow_tags)
    list(JOIN slow_tags "," slow_spec)
    add_test(NAME ${name}_slow COMMAND ${program} "-#" "${slow_spec}")
    set_tests_properties(${name}_slow PROPERTIES ENVIRONMENT OMP_NUM_THREADS=1 LABELS slow)
  endif()
endfunction()

# Each area of the library keeps its tests in its own folder.
file(GLOB grains_test_areas LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS grains_test_areas)
  get_filename_component(area ${dir} NAME)
  if(Catch2_FOUND AND IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt
     AND NOT area MATCHES "^(consumer|failtest)$")
    add_subdirectory(${area})
  endif()
endforeach()

# Every public header compiles on its own, and twice in one unit (include guards). A compile-only
# check: the sanitizer build turns it off, the Release build has already done it. It compiles for
# the baseline instruction set (no GRAINS_NATIVE): the paths a user's build without -march=native
# takes (the tests take the native ones).
# <Eigen/Core> is parsed once for the check (a precompiled header), in the units of the headers
# that include Eigen themselves, directly or through the grains headers they include: each such
# unit reads Eigen/Core anyway (every Eigen module includes it), so reading it first changes no
# verdict, and a header that does not reach Eigen is compiled without it. Parsing Eigen/Core was
# most of such a unit's time (docs/building.md, "The test suite").
option(GRAINS_HEADER_CHECK "Compile every public header on its own" ON)
# grains_reaches_eigen(<file> <out>): whether <file> includes an Eigen header, itself or through
# the grains headers it includes (every #include in include/ is unconditional; the answers are
# cached in global properties).
function(grains_reaches_eigen file out)
  string(MAKE_C_IDENTIFIER "${file}" key)
  get_property(known GLOBAL PROPERTY grains_eigen_${key} SET)
  if(known)
    get_property(reaches GLOBAL PROPERTY grains_eigen_${key})
    set(${out} ${reaches} PARENT_SCOPE)
    return()
  endif()
  file(STRINGS ${file} includes REGEX "^#include <(grains|Eigen)/")
  set(reaches OFF)
  foreach(line IN LISTS includes)
    if(line MATCHES "^#include <Eigen/")
      set(reaches ON)
      break()
    endif()
    string(REGEX REPLACE "^#include <([^>]+)>.*" "\\1" included "${line}")
    grains_reaches_eigen(${PROJECT_SOURCE_DIR}/include/${included} included_reaches)
    if(included_reaches)
      set(reaches ON)
      break()
    endif()
  endforeach()
  set_property(GLOBAL PROPERTY grains_eigen_${key} ${reaches})
  set(${out} ${reaches} PARENT_SCOPE)
endfunction()
if(GRAINS_HEADER_CHECK)
  file(GLOB_RECURSE grains_public_headers CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/include
       ${PROJECT_SOURCE_DIR}/include/grains/*.hpp)
  if(NOT TARGET grains_mpi)  # without MPI, the headers that include <mpi.h> are left out
    foreach(header IN LISTS grains_public_headers)
      file(STRINGS ${PROJECT_SOURCE_DIR}/include/${header} needs_mpi REGEX "^#include <mpi.h>")
      if(needs_mpi)
        list(REMOVE_ITEM grains_public_headers ${header})
      endif()
    endforeach()
  endif()
  set(header_check_sources)
  foreach(header IN LISTS grains_public_headers)
    string(MAKE_C_IDENTIFIER ${header} id)
    set(src ${CMAKE_CURRENT_BINARY_DIR}/header_check/${id}.cpp)
    file(CONFIGURE OUTPUT ${src} CONTENT "#include <${header}>\n#include <${header}>\n")
    list(APPEND header_check_sources ${src})
    grains_reaches_eigen(${PROJECT_SOURCE_DIR}/include/${header} reaches)
    if(NOT reaches)
      set_source_files_properties(${src} PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
    endif()
  endforeach()
  add_library(grains_header_check OBJECT ${header_check_sources})
  target_link_libraries(grains_header_check PRIVATE grains::grains grains_project_warnings
                        $<TARGET_NAME_IF_EXISTS:grains_mpi>)
  target_precompile_headers(grains_header_check PRIVATE <Eigen/Core>)
endif()

# Must-not-compile tests: each file names the diagnostic it must produce in a line
#   // GRAINS_EXPECT_ERROR: <regular expression>
# Each file and its control are checked with -fsyntax-only (object libraries that write no
# object): every diagnostic they are about is the front end's (concepts, static_assert, overload
# resolution, template instantiation), which -fsyntax-only runs in full; code generation would add
# CPU time and no check (docs/building.md, "The test suite"). Where the header check is built, a
# file that reaches Eigen reads <Eigen/Core> from the check's precompiled header, as the header
# check's units do (the same verdicts).
file(GLOB grains_failtests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/failtest/*.cpp)
foreach(src IN LISTS grains_failtests)
  get_filename_component(stem ${src} NAME_WE)
  file(STRINGS ${src} expect REGEX "// GRAINS_EXPECT_ERROR: ")
  string(REGEX REPLACE ".*// GRAINS_EXPECT_ERROR: " "" expect "${expect}")
  if(expect STREQUAL "")
    message(FATAL_ERROR "${src} lacks a '// GRAINS_EXPECT_ERROR: <regex>' line")
  endif()
  add_library(failtest_${stem} OBJECT EXCLUDE_FROM_ALL ${src})
  target_link_libraries(failtest_${stem} PRIVATE grains::grains)
  target_compile_options(failtest_${stem} PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fsyntax-only>)
  grains_reaches_eigen(${src} reaches)
  set(failtest_pch OFF)
  if(TARGET grains_header_check AND reaches)
    set(failtest_pch ON)
    target_precompile_headers(failtest_${stem} REUSE_FROM grains_header_check)
  endif()
  add_test(NAME failtest_${stem}
           COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target failtest_${stem})
  set_tests_properties(failtest_${stem} PROPERTIES PASS_REGULAR_EXPRESSION "${expect}" LABELS build)
endforeach()
# The controls: every file with GRAINS_FAILTEST_CONTROL defined must compile, so that each failure
# is the one intended. They compile in one unit, which parses the library once instead of once a
# file: each file in a namespace of its own (its `main` an ordinary function there), after every
# header any of them includes, at file scope (the includes inside the namespaces then read nothing
# new). A control's diagnostics name its own file and line.
set(controls_unit "// Generated by tests/CMakeLists.txt: the must-not-compile tests' controls.\n")
foreach(src IN LISTS grains_failtests)
  file(STRINGS ${src} includes REGEX "^#include ")
  foreach(line IN LISTS includes)
    if(line MATCHES "^#include \"([^\"]+)\"")
      set(line "#include \"${CMAKE_CURRENT_SOURCE_DIR}/failtest/${CMAKE_MATCH_1}\"")
    endif()
    string(FIND "${controls_unit}" "${line}\n" known)
    if(known EQUAL -1)
      string(APPEND controls_unit "${line}\n")
    endif()
  endforeach()
endforeach()
foreach(src IN LISTS grains_failtests)
  get_filename_component(stem ${src} NAME_WE)
  string(APPEND controls_unit "namespace grains_failtest_control_${stem} {\n#include \"${src}\"\n}\n")
endforeach()
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/failtest_controls.cpp.new "${controls_unit}")
file(COPY_FILE ${CMAKE_CURRENT_BINARY_DIR}/failtest_controls.cpp.new
     ${CMAKE_CURRENT_BINARY_DIR}/failtest_controls.cpp ONLY_IF_DIFFERENT)
add_library(failtest_controls OBJECT EXCLUDE_FROM_ALL ${CMAKE_CURRENT_BINARY_DIR}/failtest_controls.cpp)
target_compile_definitions(failtest_controls PRIVATE GRAINS_FAILTEST_CONTROL)
target_link_libraries(failtest_controls PRIVATE grains::grains)
# (-Wno-return-type: a `main` in a namespace is an ordinary function, without main's implied
# return 0.)
target_compile_options(failtest_controls PRIVATE
                       $<$<CXX_COMPILER_ID:GNU,Clang>:-fsyntax-only -Wno-return-type>)
if(TARGET grains_header_check)
  target_precompile_headers(failtest_controls REUSE_FROM grains_header_check)
endif()
add_test(NAME failtest_controls
         COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target failtest_controls)
set_tests_properties(failtest_controls PROPERTIES LABELS build)

# The README's first ```cpp block, built with grains' own flags and run (exit 0): the README shows
# a program that builds and runs. A block without main() is statements: its leading #include,
# `using namespace` and blank lines stay at file scope, the rest becomes main's body. CMake runs
# again when README.md changes. Not in the sanitizer tree: it runs the scene types of test_step's
# cases, which that tree runs, for 2 ms of settling (docs/building.md, "The test suite").
if(NOT GRAINS_SANITIZE)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/README.md)
  file(READ ${PROJECT_SOURCE_DIR}/README.md readme)
  string(FIND "${readme}" "```cpp\n" readme_begin)
  if(readme_begin EQUAL -1)
    message(FATAL_ERROR "README.md has no ```cpp block; test readme_program compiles the first one")
  endif()
  math(EXPR readme_begin "${readme_begin} + 7")
  string(SUBSTRING "${readme}" ${readme_begin} -1 readme)
  string(FIND "${readme}" "```" readme_end)
  if(readme_end EQUAL -1)
    message(FATAL_ERROR "README.md: the first ```cpp block is not closed by ```")
  endif()
  string(SUBSTRING "${readme}" 0 ${readme_end} readme)
  if(NOT readme MATCHES "(^|\n)[^\n]*main\\(")
    string(REGEX MATCH "^(([ \t]*(#|using namespace)[^\n]*)?\n)*" readme_head "${readme}")
    string(LENGTH "${readme_head}" readme_head_length)
    string(SUBSTRING "${readme}" ${readme_head_length} -1 readme_body)
    set(readme "${readme_head}int main() {\n${readme_body}}\n")
  endif()
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/readme_program.cpp.new "${readme}")
  file(COPY_FILE ${CMAKE_CURRENT_BINARY_DIR}/readme_program.cpp.new
       ${CMAKE_CURRENT_BINARY_DIR}/readme_program.cpp ONLY_IF_DIFFERENT)
  add_executable(readme_program ${CMAKE_CURRENT_BINARY_DIR}/readme_program.cpp)
  target_link_libraries(readme_program PRIVATE grains::grains grains_project_options)
  add_test(NAME readme_program COMMAND readme_program)
endif()

# Consumers: one through the installed package (find_package), one through add_subdirectory.
set(consumer_prefix ${CMAKE_CURRENT_BINARY_DIR}/consumer-prefix)
add_test(NAME consumer_install
         COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${consumer_prefix})
set_tests_properties(consumer_install PROPERTIES FIXTURES_SETUP grains_installed LABELS build)
add_test(NAME consumer_find_package
         COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test
                 ${CMAKE_CURRENT_SOURCE_DIR}/consumer/find_package
                 ${CMAKE_CURRENT_BINARY_DIR}/consumer-find-package
                 --build-generator ${CMAKE_GENERATOR}
                 --build-options -DCMAKE_PREFIX_PATH=${consumer_prefix}
                                 -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
                 --test-command grains_consumer)
set_tests_properties(consumer_find_package PROPERTIES FIXTURES_REQUIRED grains_installed LABELS build)
# The examples of docs/extending.md (a contact part, a couple part, a whole law, a field, a
# long-range potential, a rotation scheme), built against the installed package as a user's
# project would build them, each checking its own physics.
add_test(NAME consumer_extending
         COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test
                 ${CMAKE_CURRENT_SOURCE_DIR}/consumer/extending
                 ${CMAKE_CURRENT_BINARY_DIR}/consumer-extending
                 --build-generator ${CMAKE_GENERATOR}
                 --build-options -DCMAKE_PREFIX_PATH=${consumer_prefix}
                                 -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
                 --test-command ${CMAKE_CTEST_COMMAND} --output-on-failure)
set_tests_properties(consumer_extending PROPERTIES FIXTURES_REQUIRED grains_installed LABELS build)
add_test(NAME consumer_add_subdirectory
         COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test
                 ${CMAKE_CURRENT_SOURCE_DIR}/consumer/add_subdirectory
                 ${CMAKE_CURRENT_BINARY_DIR}/consumer-add-subdirectory
                 --build-generator ${CMAKE_GENERATOR}
                 --build-options -DGRAINS_SOURCE_DIR=${PROJECT_SOURCE_DIR}
                                 -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
                 --test-command grains_consumer)
set_tests_properties(consumer_add_subdirectory PROPERTIES LABELS build)
# A consumer whose build has no OpenMP (GRAINS_OPENMP=OFF: the same as a compiler without it):
# the library still builds and runs, serially, and refuses more than one thread.
add_test(NAME consumer_no_openmp
         COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test
                 ${CMAKE_CURRENT_SOURCE_DIR}/consumer/add_subdirectory
                 ${CMAKE_CURRENT_BINARY_DIR}/consumer-no-openmp
                 --build-generator ${CMAKE_GENERATOR}
                 --build-options -DGRAINS_SOURCE_DIR=${PROJECT_SOURCE_DIR} -DGRAINS_OPENMP=OFF
                                 -DGRAINS_BUILD_TESTS=OFF -DGRAINS_BUILD_EXAMPLES=OFF
                                 -DGRAINS_BUILD_BENCHMARKS=OFF -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
                 --test-command grains_consumer no-openmp)
set_tests_properties(consumer_no_openmp PROPERTIES LABELS build)
