# The MPI layer (include/grains/mpi/), where MPI was found (grains::mpi): plain programs run on
# 1, 2 and 3 ranks (some on 4). Open MPI refuses more ranks than cores without --oversubscribe, and to run as
# root without its two environment variables (a CI container runs as root).
if(NOT TARGET grains_mpi)
  return()
endif()
execute_process(COMMAND ${MPIEXEC_EXECUTABLE} --version OUTPUT_VARIABLE grains_mpiexec_version
                ERROR_QUIET)
set(grains_mpiexec_flags ${MPIEXEC_PREFLAGS})
if(grains_mpiexec_version MATCHES "Open MPI|OpenRTE")
  list(APPEND grains_mpiexec_flags --oversubscribe)
endif()
# mpi_exact_sum: grains::mpi::all_sum; mpi_step_vote: grains::mpi::all_vote; mpi_body_exchange:
# grains::mpi::migrate and GhostExchange; mpi_distributed_step: grains::mpi::DistributedSimulation
# against the serial Simulation (these two also on 4 ranks, more than this machine's cores).
foreach(program mpi_exact_sum mpi_step_vote mpi_body_exchange mpi_distributed_step)
  add_executable(${program} ${program}.cpp)
  target_link_libraries(${program} PRIVATE grains::mpi grains_project_options)
  set(rank_counts 1 2 3)
  if(program MATCHES "mpi_body_exchange|mpi_distributed_step")
    list(APPEND rank_counts 4)
  endif()
  foreach(ranks IN LISTS rank_counts)
    add_test(NAME ${program}_${ranks}
             COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks} ${grains_mpiexec_flags}
                     $<TARGET_FILE:${program}> ${MPIEXEC_POSTFLAGS})
    set_tests_properties(${program}_${ranks} PROPERTIES LABELS mpi PROCESSORS ${ranks}
      ENVIRONMENT "OMP_NUM_THREADS=1;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
  endforeach()
endforeach()
