# notebooks/run_overview.ipynb executed on a tiny run (issue 3). This file is both the
# registration (included by tests/CMakeLists.txt) and the test script (cmake -P).
if(CMAKE_SCRIPT_MODE_FILE)
  file(REMOVE_RECURSE ${OUT})
  file(MAKE_DIRECTORY ${OUT})
  execute_process(COMMAND ${CHUTE} dem run -o ${OUT}/tiny.h5 --quiet
                          --set geometry.length=6 --set geometry.width=6 --set geometry.holdup=1
                          --set run.duration=2 --set run.threads=1 --set output.series_interval=0.05
                          --set output.snapshot_interval=1 --set run.average_window=1
                  RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "chute dem run failed (${rc})")
  endif()
  set(ENV{CHUTE_RUN_FILE} ${OUT}/tiny.h5)
  set(ENV{CHUTE_NOTEBOOK_OUT} ${OUT})
  set(ENV{MPLBACKEND} Agg)
  execute_process(COMMAND /usr/bin/python3 -m nbconvert --to notebook --execute
                          ${SRC}/notebooks/run_overview.ipynb --output-dir ${OUT}
                          --output run_overview.executed.ipynb
                  RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "run_overview.ipynb failed to execute (${rc})")
  endif()
  foreach(png vl energy wall_forces contacts)
    if(NOT EXISTS ${OUT}/run_overview_${png}.png)
      message(FATAL_ERROR "run_overview.ipynb wrote no run_overview_${png}.png")
    endif()
  endforeach()
  return()
endif()

add_test(NAME "notebook: run_overview"
         COMMAND ${CMAKE_COMMAND} -DCHUTE=$<TARGET_FILE:chute> -DSRC=${CMAKE_SOURCE_DIR}
                 -DOUT=${CMAKE_BINARY_DIR}/notebook_run_overview -P ${CMAKE_CURRENT_LIST_FILE})
set_tests_properties("notebook: run_overview" PROPERTIES LABELS "notebooks;dem" TIMEOUT 300)
