# The paper-figure notebooks (notebooks/paper_*.ipynb, issue 8) executed with nbconvert on the
# committed sweep index data/dem/index.csv (and the summary-only run files it names); each test
# then checks that the notebook wrote its PNGs and that they are not empty. This file is both the
# registration (included by tests/CMakeLists.txt) and the test script (cmake -P, one notebook per
# call: -DNOTEBOOK=<name> -DPNGS=<a,b,...> -DINDEX=... -DSRC=... -DOUT=...).
if(CMAKE_SCRIPT_MODE_FILE)
  if(NOT EXISTS ${INDEX})
    message(FATAL_ERROR "no sweep index at ${INDEX}: the paper notebooks run on committed data; "
                        "commit data/dem/ (index.csv and the summary-only run files it names, "
                        "written by `chute sweep index`) before running this test")
  endif()
  file(REMOVE_RECURSE ${OUT})
  file(MAKE_DIRECTORY ${OUT}/figures)
  set(ENV{CHUTE_INDEX} ${INDEX})
  set(ENV{CHUTE_FIGURES} ${OUT}/figures)
  set(ENV{MPLBACKEND} Agg)
  set(ENV{PYTHONDONTWRITEBYTECODE} 1) # no __pycache__ next to chute_nb.py in the source tree
  set(ENV{CHUTE_REQUIRE_DATA} 1)      # a figure of "no data" placeholders fails (chute_nb.py)
  unset(ENV{CHUTE_CALIBRATION})      # the committed figures draw the paper's constants
  unset(ENV{CHUTE_HOLDUP})
  execute_process(COMMAND /usr/bin/python3 -m nbconvert --to notebook --execute
                          --ExecutePreprocessor.timeout=600
                          --output-dir ${OUT} --output ${NOTEBOOK}.executed.ipynb
                          ${SRC}/notebooks/${NOTEBOOK}.ipynb
                  RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${NOTEBOOK}.ipynb failed to execute (${rc}) on ${INDEX}")
  endif()
  string(REPLACE "," ";" _pngs "${PNGS}")
  foreach(png ${_pngs})
    set(p ${OUT}/figures/${NOTEBOOK}_${png}.png)
    if(NOT EXISTS ${p})
      message(FATAL_ERROR "${NOTEBOOK}.ipynb wrote no ${NOTEBOOK}_${png}.png")
    endif()
    file(SIZE ${p} size)
    if(size LESS 1000)
      message(FATAL_ERROR "${p} is only ${size} bytes")
    endif()
  endforeach()
  message(STATUS "${NOTEBOOK}: figures in ${OUT}/figures")
  return()
endif()

set(_paper_index ${CMAKE_SOURCE_DIR}/data/dem/index.csv)
if(NOT EXISTS ${_paper_index})
  message(WARNING "data/dem/index.csv is missing: the paper notebook tests are registered but "
                  "will fail until the dataset is committed")
endif()
# notebook name -> the PNGs it must write (<name>_<png>.png)
set(_paper_notebooks
    "paper_cross_sections:phi,T,vorticity"
    "paper_profiles:vertical,transverse"
    "paper_order_parameters:vs_theta,skewness_t"
    "paper_scaling:VL_theta,collapse,boundary_velocity"
    "paper_friction:mu_Fr,slip,spin"
    "paper_phase_diagram:map")
foreach(_entry ${_paper_notebooks})
  string(REPLACE ":" ";" _parts ${_entry})
  list(GET _parts 0 _nb)
  list(GET _parts 1 _pngs)
  add_test(NAME "notebook: ${_nb}"
           COMMAND ${CMAKE_COMMAND} -DNOTEBOOK=${_nb} -DPNGS=${_pngs} -DINDEX=${_paper_index}
                   -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${CMAKE_BINARY_DIR}/notebook_paper/${_nb}
                   -P ${CMAKE_CURRENT_LIST_FILE})
  set_tests_properties("notebook: ${_nb}" PROPERTIES LABELS "notebooks;paper" TIMEOUT 900)
endforeach()

# Data missing: the committed index without the run files it names. The notebooks then draw
# "no data" placeholder panels (PNGs of 12 kB, which once passed the size check above); with
# CHUTE_REQUIRE_DATA the figures check refuses them, naming the placeholders.
if(EXISTS ${_paper_index})
  set(_nodata ${CMAKE_BINARY_DIR}/notebook_paper_nodata)
  file(MAKE_DIRECTORY ${_nodata})
  file(COPY ${_paper_index} DESTINATION ${_nodata})
  add_test(NAME "notebook: paper_cross_sections fails without its run files"
           COMMAND ${CMAKE_COMMAND} -DNOTEBOOK=paper_cross_sections -DPNGS=phi,T,vorticity
                   -DINDEX=${_nodata}/index.csv -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${_nodata}/out
                   -P ${CMAKE_CURRENT_LIST_FILE})
  set_tests_properties("notebook: paper_cross_sections fails without its run files" PROPERTIES
    LABELS "notebooks;paper" TIMEOUT 900
    PASS_REGULAR_EXPRESSION "figures drawn without their data.*no run file with /fields")
endif()
