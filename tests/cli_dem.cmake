add_test(NAME "cli: dem" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/cli_dem.sh $<TARGET_FILE:chute>)
set_tests_properties("cli: dem" PROPERTIES LABELS "dem;cli")
