# Continuum part (issue 7).
# The compare tests write synthetic run files with chute::runfile::write_run_summary_file, so
# test_continuum links the run-file library (chute_continuum itself uses only RunSummary's
# inline parts and does not link HDF5).
if(TARGET test_continuum)
endif()

# notebooks/model_vs_dem.ipynb executed on synthetic inputs: model lines from
# `chute predict --json` (grid and transverse profile), DEM points from synthetic run files
# written with h5py in the run-file layout; the test checks the notebook runs and writes PNGs.
add_test(NAME "continuum: notebook model_vs_dem"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/continuum/run_notebook_test.sh
                 $<TARGET_FILE:chute> ${CMAKE_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/notebook_model_vs_dem)
set_tests_properties("continuum: notebook model_vs_dem" PROPERTIES LABELS "continuum;notebook"
                     TIMEOUT 600)
