# `chute demo` (the README's first command): the quick variant end to end, twice (the second
# reuses the runs), and bad usage. Label demo.
add_test(NAME "demo: quick pipeline and reuse"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/demo_quick.sh $<TARGET_FILE:chute>)
set_tests_properties("demo: quick pipeline and reuse" PROPERTIES LABELS "demo;cli" TIMEOUT 1200)
