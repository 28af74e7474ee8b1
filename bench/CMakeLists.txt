# Microbenchmarks (Google Benchmark). Run: build/bench/<name> --benchmark_counters_tabular=true
# grains_add_benchmark(<name> <source> <library>...): the benchmark <name>, linked to the
# libraries named. With GRAINS_BENCH_SYNTAX_ONLY the default build checks its source with
# -fsyntax-only (<name>_syntax: every template it instantiates, every warning of the front end, as
# errors with GRAINS_WERROR) and builds the program itself only on request (`--target <name>`).
function(grains_add_benchmark name src)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ${ARGN} grains_project_options)
  if(GRAINS_BENCH_SYNTAX_ONLY)
    set_target_properties(${name} PROPERTIES EXCLUDE_FROM_ALL ON)
    add_library(${name}_syntax OBJECT ${src})
    target_link_libraries(${name}_syntax PRIVATE ${ARGN} grains_project_options)
    target_compile_options(${name}_syntax PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fsyntax-only>)
    # -fsyntax-only writes no object: the launcher writes an empty one once the check has passed,
    # so that a later build checks the source again only when it or a header it reads changes.
    set_target_properties(${name}_syntax PROPERTIES
                          CXX_COMPILER_LAUNCHER ${PROJECT_SOURCE_DIR}/cmake/syntax_only_stamp.sh)
  endif()
endfunction()

# bench_mpi: the distributed step's per-rank work and messages; ping_pong: one message's time
# between two ranks by size (plain MPI programs, run with mpirun; docs/mpi.md), where the MPI
# layer is built.
if(TARGET grains_mpi)
  grains_add_benchmark(bench_mpi mpi/bench_mpi.cpp grains::mpi)
  grains_add_benchmark(ping_pong mpi/ping_pong.cpp MPI::MPI_CXX)
endif()
find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "grains: Google Benchmark not found (Debian: libbenchmark-dev); benchmarks skipped")
  return()
endif()

file(GLOB grains_bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src IN LISTS grains_bench_sources)
  get_filename_component(stem ${src} NAME_WE)
  grains_add_benchmark(${stem} ${src} grains::grains benchmark::benchmark)
endforeach()
