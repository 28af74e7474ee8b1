# Microbenchmarks (Google Benchmark). Run: build/bench/<name> --benchmark_counters_tabular=true
# bench_mpi: the distributed step's per-rank work and messages; ping_pong: one message's time
# between two ranks by size (plain MPI programs, run with mpirun; docs/mpi.md), where the MPI
# layer is built.
if(TARGET grains_mpi)
  add_executable(bench_mpi mpi/bench_mpi.cpp)
  target_link_libraries(bench_mpi PRIVATE grains::mpi grains_project_options)
  add_executable(ping_pong mpi/ping_pong.cpp)
  target_link_libraries(ping_pong PRIVATE MPI::MPI_CXX grains_project_options)
endif()
find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "grains: Google Benchmark not found (Debian: libbenchmark-dev); benchmarks skipped")
  return()
endif()

function(grains_add_benchmark name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE grains::grains grains_project_options benchmark::benchmark)
endfunction()

file(GLOB grains_bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src IN LISTS grains_bench_sources)
  get_filename_component(stem ${src} NAME_WE)
  grains_add_benchmark(${stem} ${src})
endforeach()
