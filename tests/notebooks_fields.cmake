# The fields notebook (notebooks/run_fields.ipynb) runs on a small synthetic run file that a
# [diag] test of test_dem writes (a stepped mini-chute with fields, profiles and S(t)).
find_program(CHUTE_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(TARGET test_dem AND CHUTE_PYTHON3)
  set(_nbf_dir ${CMAKE_CURRENT_BINARY_DIR}/notebook_fields)
  file(MAKE_DIRECTORY ${_nbf_dir})
  set(_nbf_run ${_nbf_dir}/run_fields_input.h5)
  add_test(NAME "notebook: fields run file"
           COMMAND ${CMAKE_COMMAND} -E env CHUTE_DIAG_RUN_FILE=${_nbf_run}
                   $<TARGET_FILE:test_dem> "diag: a run file with fields for the notebook")
  set_tests_properties("notebook: fields run file" PROPERTIES FIXTURES_SETUP diag_fields_file
                       LABELS notebook)
  add_test(NAME "notebook: run_fields"
           COMMAND ${CMAKE_COMMAND} -E env CHUTE_RUN_FILE=${_nbf_run} CHUTE_FIG_DIR=${_nbf_dir}
                   ${CHUTE_PYTHON3} -m nbconvert --to notebook --execute --output-dir ${_nbf_dir}
                   --output run_fields_executed.ipynb ${CMAKE_SOURCE_DIR}/notebooks/run_fields.ipynb)
  set_tests_properties("notebook: run_fields" PROPERTIES FIXTURES_REQUIRED diag_fields_file
                       LABELS notebook TIMEOUT 300)
endif()
