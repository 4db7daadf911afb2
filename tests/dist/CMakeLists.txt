# The data-parallel step over ranks, ranks being threads here (every build).
add_executable(test_dist test_ranks_in_threads.cpp)
target_link_libraries(test_dist PRIVATE mograd_train GTest::gtest_main)
gtest_discover_tests(test_dist)

# `mpirun -np N mograd train cleaner|regressor|inpaint` and `mograd repro` (train/dist/),
# registered only when CMake found MPI: without it there is no MPI path to test. Every job
# stays on this machine: TCP over loopback alone (the out-of-band channel included), --oversubscribe for a 2-core machine,
# --allow-run-as-root for CI.
if(NOT MPI_CXX_FOUND)
  # The one-process session (train/dist/rank_session_single.cpp): alone it runs; one of
  # several copies that mpirun started (its environment says so) refuses, writing nothing.
  add_test(NAME RankSession.without_mpi_runs_alone_and_refuses_mpirun_copies COMMAND sh -c
    "set -e; M=$<TARGET_FILE:mograd>; cd ${CMAKE_CURRENT_BINARY_DIR}; rm -f alone.h5 copy.h5
     $M synth --preset demo --out alone.h5 > /dev/null
     if env OMPI_COMM_WORLD_SIZE=2 $M synth --preset demo --out copy.h5 2> copy.err; then exit 1; fi
     grep -q 'mpirun started 2 copies of this mograd, which was built without MPI' copy.err
     test -s alone.h5 && test ! -e copy.h5")
  set_tests_properties(RankSession.without_mpi_runs_alone_and_refuses_mpirun_copies PROPERTIES TIMEOUT 60)
  return()
endif()
set(mpirun ${MPIEXEC_EXECUTABLE} --allow-run-as-root --oversubscribe --bind-to none
    --mca btl self,tcp --mca btl_tcp_if_include lo --mca oob_tcp_if_include lo)
set(dist_dir ${CMAKE_CURRENT_BINARY_DIR}/dist_work)

add_test(NAME dist.cleaner_same_bits_as_one_process
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/same_bits.sh $<TARGET_FILE:mograd> ${dist_dir}/same_bits ${mpirun})
add_test(NAME dist.regressor_same_bits_as_one_process
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/regressor_same_bits.sh $<TARGET_FILE:mograd> ${dist_dir}/regressor_same_bits ${mpirun})
add_test(NAME dist.inpaint_same_bits_as_one_process
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/inpaint_same_bits.sh $<TARGET_FILE:mograd> ${dist_dir}/inpaint_same_bits ${mpirun})
add_test(NAME dist.mismatched_ranks_refused
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/refusals.sh $<TARGET_FILE:mograd> ${dist_dir}/refusals ${mpirun})
add_test(NAME dist.faults_stop_the_job
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/faults.sh $<TARGET_FILE:mograd> ${dist_dir}/faults ${mpirun})
add_test(NAME dist.repro_shared_by_ranks
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/repro.sh $<TARGET_FILE:mograd> ${dist_dir}/repro ${mpirun})
add_test(NAME dist.repro_stopped_rank_stops_the_job
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/repro_stopped_rank.sh $<TARGET_FILE:mograd> ${dist_dir}/repro_stopped ${mpirun})
add_test(NAME dist.only_rank0_writes
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/only_rank0_writes.sh $<TARGET_FILE:mograd> ${dist_dir}/only_rank0_writes ${mpirun})
add_test(NAME dist.mismatched_binary_refused
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mismatched_binary.sh $<TARGET_FILE:mograd> ${dist_dir}/mismatched_binary ${mpirun})
set_tests_properties(dist.cleaner_same_bits_as_one_process dist.regressor_same_bits_as_one_process
                     dist.inpaint_same_bits_as_one_process dist.mismatched_ranks_refused dist.faults_stop_the_job
                     dist.repro_shared_by_ranks dist.repro_stopped_rank_stops_the_job dist.only_rank0_writes
                     dist.mismatched_binary_refused PROPERTIES TIMEOUT 240)
