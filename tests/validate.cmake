# `chute validate`: the reduced model out of sample, on synthetic runs of known truth (needs h5py).
add_test(NAME "cli: validate" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/validate.sh $<TARGET_FILE:chute>)
set_tests_properties("cli: validate" PROPERTIES LABELS "continuum;cli" TIMEOUT 300)
