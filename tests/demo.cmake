# `chute demo` (the README's first command). Label demo.
# The dataset demo on the committed data/dem/ (its short DEM run cut to 0.6 time units): the
# table against the committed summaries, `chute compare` and `chute validate`; the calibration
# against `chute calibrate closures`; the figures; the short run; a missing dataset.
add_test(NAME "demo: dataset, table, calibration, figures, short run"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/demo_dataset.sh $<TARGET_FILE:chute>
                 ${CMAKE_SOURCE_DIR})
set_tests_properties("demo: dataset, table, calibration, figures, short run"
                     PROPERTIES LABELS "demo;cli" TIMEOUT 600)
# The tiny sweep's pipeline check (--quick) end to end, twice (the second reuses the runs), and
# bad usage.
add_test(NAME "demo: quick pipeline and reuse"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/demo_quick.sh $<TARGET_FILE:chute>)
set_tests_properties("demo: quick pipeline and reuse" PROPERTIES LABELS "demo;cli" TIMEOUT 1200)
