cmake_minimum_required(VERSION 3.21)  # PROJECT_IS_TOP_LEVEL
project(grains VERSION 0.1.0 DESCRIPTION "Header-only DEM of rigid multi-sphere particles" LANGUAGES CXX)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(GRAINS_BUILD_TESTS "Build the grains test suite" ${PROJECT_IS_TOP_LEVEL})
option(GRAINS_BUILD_EXAMPLES "Build the grains examples and tools" ${PROJECT_IS_TOP_LEVEL})
option(GRAINS_BUILD_BENCHMARKS "Build the grains benchmarks (needs Google Benchmark)" ${PROJECT_IS_TOP_LEVEL})
option(GRAINS_BENCH_SYNTAX_ONLY
       "The default build checks the benchmarks' sources with -fsyntax-only; each builds on request" OFF)
option(GRAINS_WERROR "Treat warnings as errors in grains' own targets" OFF)
option(GRAINS_NATIVE "Compile grains' own executables with -march=native" ON)
option(GRAINS_SANITIZE "Build grains' own executables with AddressSanitizer + UBSan" OFF)
option(GRAINS_SANITIZE_USE_AFTER_SCOPE
       "With GRAINS_SANITIZE: also catch stack variables used after their scope ends" ON)
option(GRAINS_SANITIZE_SIMD
       "With GRAINS_SANITIZE: SIMD contact lanes in every unit (OFF: in the lane tests only)" OFF)
option(GRAINS_OPENMP "Run each Simulation's passes on OpenMP threads when the compiler has OpenMP" ON)
option(GRAINS_MPI "Provide grains::mpi (include/grains/mpi/) when MPI is found" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_library(grains INTERFACE)
add_library(grains::grains ALIAS grains)
target_compile_features(grains INTERFACE cxx_std_20)
target_include_directories(grains INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(grains INTERFACE Eigen3::Eigen)
# OpenMP is optional: without it (or with GRAINS_OPENMP=OFF) every Simulation runs serially
# through the same code, with the same results (include/grains/core/parallel.hpp).
set(GRAINS_USES_OPENMP 0)
if(GRAINS_OPENMP)
  find_package(OpenMP COMPONENTS CXX)
  if(OpenMP_CXX_FOUND)
    target_link_libraries(grains INTERFACE OpenMP::OpenMP_CXX)
    set(GRAINS_USES_OPENMP 1)
  endif()
endif()

# MPI is optional and opt-in: grains::mpi adds MPI to what links it (the headers under
# include/grains/mpi/ need it); grains::grains never links MPI, so serial users are untouched.
set(GRAINS_USES_MPI 0)
set(grains_export_targets grains grains_native)
if(GRAINS_MPI)
  find_package(MPI COMPONENTS CXX QUIET)
  if(MPI_CXX_FOUND)
    add_library(grains_mpi INTERFACE)
    add_library(grains::mpi ALIAS grains_mpi)
    set_target_properties(grains_mpi PROPERTIES EXPORT_NAME mpi)
    target_link_libraries(grains_mpi INTERFACE grains MPI::MPI_CXX)
    set(GRAINS_USES_MPI 1)
    list(APPEND grains_export_targets grains_mpi)
  else()
    message(STATUS "grains: MPI not found (Debian: libopenmpi-dev); grains::mpi and its tests are "
                   "skipped")
  endif()
endif()

# Opt-in for consumers: grains::native compiles what links it for the building machine's
# instruction set (-march=native with GCC and Clang; nothing elsewhere), which widens the SIMD
# contact lanes and speeds a step about 1.9x on an AVX-512 machine (docs/building.md). The binary
# then runs only on machines with that instruction set, so grains::grains never adds it.
add_library(grains_native INTERFACE)
add_library(grains::native ALIAS grains_native)
set_target_properties(grains_native PROPERTIES EXPORT_NAME native)
target_compile_options(grains_native INTERFACE $<$<CXX_COMPILER_ID:GNU,Clang>:-march=native>)

# Flags for grains' own targets (tests, examples, benchmarks); never propagated to users.
# grains_project_warnings: the warnings alone (the header check, which compiles for the baseline
# instruction set); grains_project_options: those, GRAINS_NATIVE and GRAINS_SANITIZE.
add_library(grains_project_warnings INTERFACE)
# Clang: the loops marked for vectorization (core/vectorize.hpp) are hints; below -O2 Clang runs no
# loop vectorizer and reports every one as failed (-Wpass-failed), which is no defect of the code.
target_compile_options(grains_project_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic>
  $<$<CXX_COMPILER_ID:Clang>:-Wno-pass-failed>
  $<$<AND:$<BOOL:${GRAINS_WERROR}>,$<CXX_COMPILER_ID:GNU,Clang>>:-Werror>)
add_library(grains_project_options INTERFACE)
target_link_libraries(grains_project_options INTERFACE grains_project_warnings)
if(GRAINS_NATIVE)
  target_link_libraries(grains_project_options INTERFACE grains_native)
endif()
if(GRAINS_SANITIZE)
  set(grains_sanitize_flags -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  # The GCC manual (-fsanitize=address) warns that sanitizers raise the rate of false positives of
  # -Wmaybe-uninitialized; one fires inside std::function in Catch2's main. All other warnings stay
  # errors.
  target_compile_options(grains_project_options INTERFACE ${grains_sanitize_flags}
                         $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  target_link_options(grains_project_options INTERFACE ${grains_sanitize_flags})
  # Use-after-scope instrumentation poisons and unpoisons the stack slot of every addressable local
  # at its scope's ends, inlined ones included: without it a unit of the sanitizer build compiles
  # in about two thirds of the CPU time with GCC 12 (docs/building.md).
  if(NOT GRAINS_SANITIZE_USE_AFTER_SCOPE)
    target_compile_options(grains_project_options INTERFACE
                           $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-sanitize-address-use-after-scope>)
  endif()
  # The SIMD lanes (std::experimental::simd) at -O1 under ASan compile to very large kernels, one
  # per combination a law chooses at run time, which dominated the sanitizer tree's build: its
  # units run one lane (GRAINS_NO_SIMD, the same kernel templates on double; docs/building.md,
  # "The test suite"). A target whose property GRAINS_SIMD_LANES is true keeps the SIMD lanes: the
  # lane tests, which sanitize the vector width's blocks and remainders.
  if(NOT GRAINS_SANITIZE_SIMD)
    target_compile_definitions(grains_project_options INTERFACE
                               $<$<NOT:$<BOOL:$<TARGET_PROPERTY:GRAINS_SIMD_LANES>>>:GRAINS_NO_SIMD>)
  endif()
endif()

if(PROJECT_IS_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

install(TARGETS ${grains_export_targets} EXPORT grainsTargets)
install(DIRECTORY include/grains DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT grainsTargets NAMESPACE grains:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/grains)
configure_package_config_file(cmake/grainsConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/grainsConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/grains)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/grainsConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/grainsConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/grainsConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/grains)

# The command-line tools (examples/*, but examples/minimal) read their flags with CLI11. Without it
# they and their tests are skipped; the library, examples/minimal and the other tests are not.
set(GRAINS_BUILD_TOOLS OFF)
if(GRAINS_BUILD_EXAMPLES)
  find_package(CLI11 2.1 CONFIG QUIET)
  if(CLI11_FOUND)
    set(GRAINS_BUILD_TOOLS ON)
  else()
    message(STATUS "grains: CLI11 2.1 not found (Debian: libcli11-dev); the command-line tools and "
                   "their tests are skipped")
  endif()
endif()

if(GRAINS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GRAINS_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(GRAINS_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
