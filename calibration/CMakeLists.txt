# The closure laws (wall friction mu(Fr), Froude number, V_b(V_L), lambda) are header-only and shared
# by calibration (to fit) and continuum (to predict), so the two cannot drift apart.
add_library(chute_laws INTERFACE)
target_include_directories(chute_laws INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/laws/include)
target_link_libraries(chute_laws INTERFACE chute_common)

file(GLOB CHUTE_CALIBRATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(chute_calibration ${CHUTE_CALIBRATION_SOURCES})
target_include_directories(chute_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(chute_calibration PUBLIC chute_laws chute_runfile GSL::gsl tomlplusplus::tomlplusplus)
# Eigen: the principal axes of the stress and strain-rate tensors (src/rheology_tensors.cpp).
target_link_libraries(chute_calibration PRIVATE Eigen3::Eigen)
file(GLOB _cli CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/*_commands.cpp)
set(CHUTE_CLI_SOURCES ${CHUTE_CLI_SOURCES} ${_cli} PARENT_SCOPE)
