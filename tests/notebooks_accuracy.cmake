# notebooks/accuracy_cost.ipynb (issue 5) executed on the committed bench/results/accuracy_cost.csv
# (written by bench/accuracy_cost.sh). This file is both the registration (included by
# tests/CMakeLists.txt) and the test script (cmake -P). The test checks that the notebook runs
# and writes its PNGs; it reads a table, so it must also pass on a SMOKE=1 table.
if(CMAKE_SCRIPT_MODE_FILE)
  if(NOT EXISTS ${CSV})
    message(FATAL_ERROR "no ${CSV}: run bench/accuracy_cost.sh (SMOKE=1 for a quick one)")
  endif()
  file(REMOVE_RECURSE ${OUT})
  file(MAKE_DIRECTORY ${OUT})
  set(ENV{CHUTE_ACCURACY_CSV} ${CSV})
  set(ENV{CHUTE_NOTEBOOK_OUT} ${OUT})
  set(ENV{MPLBACKEND} Agg)
  execute_process(COMMAND /usr/bin/python3 -m nbconvert --to notebook --execute
                          ${SRC}/notebooks/accuracy_cost.ipynb --output-dir ${OUT}
                          --output accuracy_cost.executed.ipynb
                  RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "accuracy_cost.ipynb failed to execute (${rc})")
  endif()
  foreach(png summary stiffness resolution window seeds)
    if(NOT EXISTS ${OUT}/accuracy_cost_${png}.png)
      message(FATAL_ERROR "accuracy_cost.ipynb wrote no accuracy_cost_${png}.png")
    endif()
  endforeach()
  return()
endif()

add_test(NAME "notebook: accuracy_cost"
         COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR}
                 -DCSV=${CMAKE_SOURCE_DIR}/bench/results/accuracy_cost.csv
                 -DOUT=${CMAKE_BINARY_DIR}/notebook_accuracy_cost -P ${CMAKE_CURRENT_LIST_FILE})
set_tests_properties("notebook: accuracy_cost" PROPERTIES LABELS "notebooks;dem;bench" TIMEOUT 300)
