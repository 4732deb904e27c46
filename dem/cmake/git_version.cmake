# Writes the code version header at build time (cmake -P), so every output records the commit
# the binary was built from, not the one CMake was configured at. Rewrites the header only when
# the text changes, so an unchanged commit rebuilds nothing.
# In: SOURCE_DIR, TEMPLATE, OUTPUT, PROJECT_VERSION.
execute_process(COMMAND git describe --always --dirty --tags WORKING_DIRECTORY ${SOURCE_DIR}
                OUTPUT_VARIABLE CHUTE_GIT_VERSION OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT CHUTE_GIT_VERSION)
  set(CHUTE_GIT_VERSION "unknown")
endif()
configure_file(${TEMPLATE} ${OUTPUT}.tmp @ONLY)
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different ${OUTPUT}.tmp ${OUTPUT})
file(REMOVE ${OUTPUT}.tmp)
