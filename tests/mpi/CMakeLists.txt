# The MPI layer (include/grains/mpi/), where MPI was found (grains::mpi): plain programs run on
# 1, 2 and 3 ranks. Open MPI refuses more ranks than cores without --oversubscribe, and to run as
# root without its two environment variables (a CI container runs as root).
if(NOT TARGET grains_mpi)
  return()
endif()
add_executable(mpi_exact_sum mpi_exact_sum.cpp)
target_link_libraries(mpi_exact_sum PRIVATE grains::mpi grains_project_options)
execute_process(COMMAND ${MPIEXEC_EXECUTABLE} --version OUTPUT_VARIABLE grains_mpiexec_version
                ERROR_QUIET)
set(grains_mpiexec_flags ${MPIEXEC_PREFLAGS})
if(grains_mpiexec_version MATCHES "Open MPI|OpenRTE")
  list(APPEND grains_mpiexec_flags --oversubscribe)
endif()
foreach(ranks 1 2 3)
  add_test(NAME mpi_exact_sum_${ranks}
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks} ${grains_mpiexec_flags}
                   $<TARGET_FILE:mpi_exact_sum> ${MPIEXEC_POSTFLAGS})
  set_tests_properties(mpi_exact_sum_${ranks} PROPERTIES LABELS mpi PROCESSORS ${ranks}
    ENVIRONMENT "OMP_NUM_THREADS=1;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
endforeach()
