file(GLOB CHUTE_CONTINUUM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(chute_continuum ${CHUTE_CONTINUUM_SOURCES})
target_include_directories(chute_continuum PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Reads calibration files only; never links GSL or the DEM engine.
target_link_libraries(chute_continuum PUBLIC chute_laws chute_runfile tomlplusplus::tomlplusplus SUNDIALS::cvode_shared
  SUNDIALS::kinsol_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
  SUNDIALS::sunmatrixband_shared SUNDIALS::sunlinsoldense_shared SUNDIALS::sunlinsolband_shared)
# apps/ (`chute predict`, `compare`, `validate`, and `demo`, which drives every part, with its
# demo_*.cpp) is compiled into the executable (top-level CMakeLists.txt), not into this library.
file(GLOB _cli CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/*.cpp)
set(CHUTE_CLI_SOURCES ${CHUTE_CLI_SOURCES} ${_cli} PARENT_SCOPE)
