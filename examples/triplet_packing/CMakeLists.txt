# The paper's scene: random packing of Σ2v(2π/3) triplets settling under gravity (README.md).
grains_add_example(triplet_packing main.cpp)
find_package(Threads REQUIRED)
target_link_libraries(triplet_packing PRIVATE Threads::Threads)
# Where MPI was found: `mpirun -np R triplet_packing` (mpi_run.cpp, its own translation unit).
if(TARGET grains_mpi)
  target_sources(triplet_packing PRIVATE mpi_run.cpp)
  target_link_libraries(triplet_packing PRIVATE grains::mpi)
  target_compile_definitions(triplet_packing PRIVATE GRAINS_TRIPLET_PACKING_MPI)
endif()
