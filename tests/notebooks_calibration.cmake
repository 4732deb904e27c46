# notebooks/friction_law.ipynb executed with nbconvert on synthetic inputs: the hidden Catch test
# "[.make_synthetic]" of test_calibration writes run files and runs `chute calibrate` to make
# calibration.toml, friction.json and scaling.json; the notebook then reads them (folder passed in
# CHUTE_CALIB_DIR; without it the notebook reads data/ in the repository) and writes PNGs.
if(TARGET test_calibration)
  set(_calib_nb_dir ${CMAKE_BINARY_DIR}/notebook_calibration)
  add_test(NAME "calibration: notebook inputs"
           COMMAND test_calibration "[.make_synthetic]")
  set_tests_properties("calibration: notebook inputs" PROPERTIES
    ENVIRONMENT "CHUTE_CALIB_SYNTH_DIR=${_calib_nb_dir}"
    FIXTURES_SETUP calibration_notebook_inputs
    LABELS "calibration;notebook")
  add_test(NAME "calibration: friction_law notebook"
           COMMAND /usr/bin/python3 -m nbconvert --to notebook --execute
                   ${CMAKE_SOURCE_DIR}/notebooks/friction_law.ipynb
                   --output-dir ${_calib_nb_dir}/executed --output friction_law.ipynb
                   --ExecutePreprocessor.timeout=300)
  set_tests_properties("calibration: friction_law notebook" PROPERTIES
    ENVIRONMENT "CHUTE_CALIB_DIR=${_calib_nb_dir};CHUTE_CALIB_OUT=${_calib_nb_dir}/figures;MPLBACKEND=Agg;CHUTE_REQUIRE_DATA=1"
    FIXTURES_REQUIRED calibration_notebook_inputs
    LABELS "calibration;notebook")
  # Its inputs missing (an empty folder): it drew nothing, expected nothing and passed; with
  # CHUTE_REQUIRE_DATA it fails, saying what is missing.
  set(_calib_nb_empty ${CMAKE_BINARY_DIR}/notebook_calibration_empty)
  file(MAKE_DIRECTORY ${_calib_nb_empty})
  add_test(NAME "calibration: friction_law notebook fails without its inputs"
           COMMAND /usr/bin/python3 -m nbconvert --to notebook --execute
                   ${CMAKE_SOURCE_DIR}/notebooks/friction_law.ipynb
                   --output-dir ${_calib_nb_empty}/executed --output friction_law.ipynb
                   --ExecutePreprocessor.timeout=300)
  set_tests_properties("calibration: friction_law notebook fails without its inputs" PROPERTIES
    ENVIRONMENT "CHUTE_CALIB_DIR=${_calib_nb_empty};MPLBACKEND=Agg;CHUTE_REQUIRE_DATA=1"
    PASS_REGULAR_EXPRESSION "no steady runs or no calibration.toml in"
    LABELS "calibration;notebook")
endif()
