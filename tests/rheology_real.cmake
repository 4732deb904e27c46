# `chute calibrate rheology` on a short real DEM run (tests/scripts/rheology_real.sh).
add_test(NAME "cli: calibrate rheology on a short DEM run"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/rheology_real.sh $<TARGET_FILE:chute>)
set_tests_properties("cli: calibrate rheology on a short DEM run" PROPERTIES LABELS "calibration;cli")
