# The committed DEM dataset (data/dem/, issue 4) through calibration and the fit-and-compare
# suite (issues 6, 7). All five runs are steady (data/dem/README.md); the H = 6 run is last.
set(_dem_runs ${CMAKE_SOURCE_DIR}/data/dem/H4_theta20.h5 ${CMAKE_SOURCE_DIR}/data/dem/H4_theta25.h5
    ${CMAKE_SOURCE_DIR}/data/dem/H4_theta30.h5 ${CMAKE_SOURCE_DIR}/data/dem/H4_theta40.h5
    ${CMAKE_SOURCE_DIR}/data/dem/H6_theta20.h5)
add_test(NAME "data: calibrate the closures on the committed DEM runs"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/data_dem.sh $<TARGET_FILE:chute>
                 ${CMAKE_CURRENT_BINARY_DIR}/data_dem ${_dem_runs})
set_tests_properties("data: calibrate the closures on the committed DEM runs"
                     PROPERTIES LABELS "data;calibration;continuum" TIMEOUT 300)

# The campaign's checks (softening, seeds, continuation, accuracy-cost tables of
# scenes/campaign/checks.py) on synthetic run files of known truth.
add_test(NAME "data: campaign checks tables"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/campaign_checks.sh ${CMAKE_SOURCE_DIR})
set_tests_properties("data: campaign checks tables" PROPERTIES LABELS "data" TIMEOUT 120)

# The campaign's calibration report (scenes/campaign/report.py) on synthetic runs of known truth.
add_test(NAME "data: campaign calibration report"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/campaign_report.sh $<TARGET_FILE:chute>
                 ${CMAKE_SOURCE_DIR})
set_tests_properties("data: campaign calibration report" PROPERTIES LABELS "data;calibration"
                     TIMEOUT 120)
