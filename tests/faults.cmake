# Faults under SIGKILL at seeded random moments, 20 kills each (tests/scripts/faults_sigkill.sh):
# a sweep's process group, `dem export`, and a run with frequent checkpoints.
foreach(mode sweep export checkpoint)
  add_test(NAME "faults: SIGKILL ${mode}"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/faults_sigkill.sh ${mode}
                   $<TARGET_FILE:chute>)
  set_tests_properties("faults: SIGKILL ${mode}" PROPERTIES LABELS "faults;cli" TIMEOUT 300)
endforeach()
