# `chute validate`: the reduced model out of sample, on synthetic runs of known truth (needs h5py).
add_test(NAME "cli: validate" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/validate.sh $<TARGET_FILE:chute>)
set_tests_properties("cli: validate" PROPERTIES LABELS "continuum;cli" TIMEOUT 300)

# The same on the committed dataset, and notebooks/validation.ipynb drawing its validate.json.
add_test(NAME "continuum: notebook validation"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/validation_notebook.sh
                 $<TARGET_FILE:chute> ${CMAKE_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/notebook_validation)
set_tests_properties("continuum: notebook validation" PROPERTIES LABELS "continuum;notebook;data"
                     TIMEOUT 600)
