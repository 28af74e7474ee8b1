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
# mpi_distributed_step with 2 threads per rank (MPI_Init_thread at MPI_THREAD_FUNNELED) on 1 and
# 2 ranks: its spheres, tetrahedra and glued triplets and the glued triplets' checkpoints. The
# threaded tests oversubscribe the cores: OMP_WAIT_POLICY=passive, since threads spinning at a
# barrier would wait for each other's time slices (speed only: 10 times on 3 ranks x 2 threads).
if(GRAINS_USES_OPENMP)
  foreach(ranks 1 2)
    math(EXPR processors "${ranks} * 2")
    add_test(NAME mpi_distributed_step_${ranks}x2
             COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks} ${grains_mpiexec_flags}
                     $<TARGET_FILE:mpi_distributed_step> --threads 2 ${MPIEXEC_POSTFLAGS})
    set_tests_properties(mpi_distributed_step_${ranks}x2 PROPERTIES LABELS mpi
      PROCESSORS ${processors}
      ENVIRONMENT "OMP_WAIT_POLICY=passive;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
  endforeach()
endif()
# examples/triplet_packing over ranks (triplet_packing_ranks.sh): the default scene for 1e-5 s
# (before its first contact) on 1, 2 and 3 ranks against the run on one process, a checkpoint on
# 2 ranks resumed on 3 and on one process, two refusals. Label slow: a checkpoint on 2 ranks at
# 5e-4 s, after the first contacts (walls from 4.2e-4 s, pairs from 4.4e-4 s; 6 sphere contacts
# at 5e-4 s), resumed on 3 ranks and on one process to 5.2e-4 s: the contacts' histories across a
# resume (the 2-rank run is the checkpoint's). threads (with OpenMP): 2048 triplets (a team of 2
# on each rank) for 4e-7 s on 2 ranks x 2 threads, the checkpoint on 2 x 2 resumed on 3 x 2 and on
# one process, against the run on one process on one thread.
set(grains_tool_cases short contacts)
if(GRAINS_USES_OPENMP)
  list(APPEND grains_tool_cases threads)
endif()
if(GRAINS_BUILD_TOOLS)
  foreach(case IN LISTS grains_tool_cases)
    set(environment OMP_NUM_THREADS=1 OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1)
    if(case STREQUAL "short")
      set(end_time 1e-5)
      set(rank_counts 1 2 3)
    elseif(case STREQUAL "threads")
      set(end_time 4e-7)
      set(rank_counts 2)
      list(APPEND environment RANK_THREADS=2 "SCENE_FLAGS=--cells 16,16,8" OMP_WAIT_POLICY=passive)
    else()
      set(end_time 5.2e-4)
      set(rank_counts)
      list(APPEND environment RESUME_AT=5e-4 RESUME_CONTACTS=1)
    endif()
    add_test(NAME triplet_packing_ranks_${case}
             COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/triplet_packing_ranks.sh
                     $<TARGET_FILE:triplet_packing> ${CMAKE_CURRENT_BINARY_DIR}/triplet_packing_${case}
                     ${end_time} ${rank_counts} -- ${MPIEXEC_EXECUTABLE} ${grains_mpiexec_flags})
    set_tests_properties(triplet_packing_ranks_${case} PROPERTIES LABELS mpi PROCESSORS 3
      ENVIRONMENT "${environment}")
  endforeach()
  set_tests_properties(triplet_packing_ranks_contacts PROPERTIES LABELS "mpi;slow")
endif()
