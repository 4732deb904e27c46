# Seeded mutation fuzzer for the run-summary / run-file readers and the scene TOML reader
# (tests/fuzz/fuzz_readers.cpp): fixed seed and counts, each mutant read in a child process; it
# prints inputs tried / refused / accepted / crashes and fails on any crash, hang or error other
# than chute's InputError. Mutants that fail are kept under the scratch directory.
add_executable(fuzz_readers ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_readers.cpp)
target_link_libraries(fuzz_readers PRIVATE chute_dem)
set(CHUTE_FUZZ_H5_COUNT 1500 CACHE STRING "HDF5 mutants the reader fuzzer tries")
set(CHUTE_FUZZ_SCENE_COUNT 3000 CACHE STRING "scene TOML mutants the reader fuzzer tries")
add_test(NAME "fuzz: run-summary, dem info and scene readers (seeded mutations)"
         COMMAND fuzz_readers ${CMAKE_CURRENT_BINARY_DIR}/fuzz_scratch
                 ${CMAKE_SOURCE_DIR}/data/dem/H4_theta20.h5 ${CHUTE_FUZZ_H5_COUNT}
                 ${CHUTE_FUZZ_SCENE_COUNT} 26)
set_tests_properties("fuzz: run-summary, dem info and scene readers (seeded mutations)"
                     PROPERTIES LABELS "dem;fuzz;sanitize" TIMEOUT 600)
