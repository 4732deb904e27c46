# `chute sweep`: unit tests (test_sweep, tests/sweep/*.cpp) and script tests of the real binary.
file(GLOB _sweep_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sweep/*.cpp)
if(_sweep_src)
  add_executable(test_sweep ${_sweep_src} $<TARGET_OBJECTS:chute_catch_main>)
  target_link_libraries(test_sweep PRIVATE chute_sweep Catch2::Catch2 GSL::gsl)
  target_compile_definitions(test_sweep PRIVATE
    CHUTE_SOURCE_DIR="${CMAKE_SOURCE_DIR}" CHUTE_BINARY="$<TARGET_FILE:chute>")
  catch_discover_tests(test_sweep TEST_PREFIX "sweep: " PROPERTIES LABELS sweep)
endif()

add_test(NAME "sweep: cli refuses a bad grid"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/sweep_validate.sh $<TARGET_FILE:chute>)
add_test(NAME "sweep: a failed run"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/sweep_failed.sh $<TARGET_FILE:chute>)
add_test(NAME "sweep: killed and resumed"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/sweep_resume.sh $<TARGET_FILE:chute>)
add_test(NAME "sweep: stiffen ladder"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/sweep_stiffen.sh $<TARGET_FILE:chute>)
set_tests_properties("sweep: cli refuses a bad grid" "sweep: a failed run" "sweep: killed and resumed"
                     "sweep: stiffen ladder"
                     PROPERTIES LABELS "sweep;cli" TIMEOUT 600)

# The MPI test needs an MPI build and a launcher; CI installs OpenMPI (.ci/setup-deps.sh).
if(MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)
  add_test(NAME "sweep: mpi 2 ranks"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/sweep_mpi.sh $<TARGET_FILE:chute>
                   ${MPIEXEC_EXECUTABLE})
  set_tests_properties("sweep: mpi 2 ranks" PROPERTIES LABELS "sweep;mpi" TIMEOUT 600)
endif()
