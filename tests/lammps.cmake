# The LAMMPS bridge (chute dem export-lammps / import-lammps) against chute's own run of the same
# scene, LAMMPS on 1 and 2 ranks. Needs Debian's lammps (.ci/setup-deps.sh); without lmp the
# script exits 77 and ctest reports the test as skipped, not passed.
add_test(NAME "lammps: export, run on 1 and 2 ranks, import, agree"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/lammps_bridge.sh $<TARGET_FILE:chute>
                 ${MPIEXEC_EXECUTABLE})
set_tests_properties("lammps: export, run on 1 and 2 ranks, import, agree" PROPERTIES
                     LABELS "dem;lammps;cli" TIMEOUT 600 SKIP_RETURN_CODE 77)
add_test(NAME "lammps: elastic energy of imported runs, closed forms"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/lammps_elastic.sh $<TARGET_FILE:chute>)
set_tests_properties("lammps: elastic energy of imported runs, closed forms" PROPERTIES
                     LABELS "dem;lammps;cli" TIMEOUT 300 SKIP_RETURN_CODE 77)
add_test(NAME "lammps: points of an MPI sweep run lmp alone; nested mpirun refused"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/lammps_nested_mpi.sh $<TARGET_FILE:chute>
                 ${MPIEXEC_EXECUTABLE})
set_tests_properties("lammps: points of an MPI sweep run lmp alone; nested mpirun refused"
                     PROPERTIES LABELS "dem;lammps;sweep" TIMEOUT 600 SKIP_RETURN_CODE 77)
add_test(NAME "lammps: an interrupted LAMMPS run resumes from its restart"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/lammps_resume.sh $<TARGET_FILE:chute>)
set_tests_properties("lammps: an interrupted LAMMPS run resumes from its restart" PROPERTIES
                     LABELS "dem;lammps;sweep" TIMEOUT 600 SKIP_RETURN_CODE 77)
