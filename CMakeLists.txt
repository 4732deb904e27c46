cmake_minimum_required(VERSION 3.25)
project(chute VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
# No -ffast-math: bit-for-bit reproducibility and IEEE NaN tripwires need strict FP.
# Three flags that change no value but let the force loop vectorise (dem/src/force_loop_passes.hpp):
# -fno-math-errno (sqrt of a negative is NaN either way; nothing reads errno), -fno-trapping-math
# (no FP traps are ever enabled, so a division may be computed in every lane and selected), and
# -ffp-contract=off, so a -march=native build does not fuse a*b+c in one loop and not in another:
# vector and scalar paths give the same bits.
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
add_compile_options(-fno-math-errno -fno-trapping-math -ffp-contract=off)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(CHUTE_BUILD_TESTS "Build the test suite" ON)
option(CHUTE_NATIVE "Tune for the build machine (-march=native)" OFF)
if(CHUTE_NATIVE)
  add_compile_options(-march=native)
  add_compile_definitions(CHUTE_NATIVE_BUILD)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(PkgConfig REQUIRED)
# Eigen: the stress and strain-rate tensors' principal axes of calibration's local mu(I).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(GSL REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(MPI COMPONENTS CXX)
find_package(SUNDIALS 6 REQUIRED)

# Code version recorded in every output file, refreshed at every build (dem/cmake/git_version.cmake)
# so a binary never reports the commit CMake was configured at.
set(CHUTE_VERSION_HEADER ${CMAKE_BINARY_DIR}/generated/chute/common/version.hpp)
set(CHUTE_VERSION_ARGS -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
    -DTEMPLATE=${CMAKE_SOURCE_DIR}/dem/common/include/chute/common/version.hpp.in
    -DOUTPUT=${CHUTE_VERSION_HEADER} -DPROJECT_VERSION=${PROJECT_VERSION})
execute_process(COMMAND ${CMAKE_COMMAND} ${CHUTE_VERSION_ARGS} -P
                        ${CMAKE_SOURCE_DIR}/dem/cmake/git_version.cmake)
add_custom_target(chute_version
                  COMMAND ${CMAKE_COMMAND} ${CHUTE_VERSION_ARGS} -P
                          ${CMAKE_SOURCE_DIR}/dem/cmake/git_version.cmake
                  BYPRODUCTS ${CHUTE_VERSION_HEADER}
                  COMMENT "code version" VERBATIM)

# Header-only pieces shared by all three parts: errors, JSON, provenance, version.
# Each target has its own include root, so a part sees only the headers of what it links.
add_library(chute_common INTERFACE)
target_include_directories(chute_common INTERFACE ${CMAKE_SOURCE_DIR}/dem/common/include
                                                  ${CMAKE_BINARY_DIR}/generated)
add_dependencies(chute_common chute_version)

add_subdirectory(dem)
add_subdirectory(calibration)
add_subdirectory(continuum)

# One executable, subcommands registered by each part (thin mains; libraries compute).
add_executable(chute dem/apps/chute.cpp ${CHUTE_CLI_SOURCES})
target_link_libraries(chute PRIVATE chute_cli chute_dem chute_process chute_sweep chute_calibration
                                    chute_continuum)

# `chute demo`: its scenes (scenes/demo/, and one of scenes/campaign/) compiled in, as
# scenes/default.toml is (dem/CMakeLists.txt), and the source tree, where it finds the notebooks
# (CHUTE_NOTEBOOKS overrides) and names the dataset in its messages.
foreach(_demo grid base)
  file(READ ${CMAKE_SOURCE_DIR}/scenes/demo/demo_${_demo}.toml CHUTE_DEMO_${_demo})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
               ${CMAKE_SOURCE_DIR}/scenes/demo/demo_${_demo}.toml)
endforeach()
# The dataset demo's short DEM run: a scene of the campaign's H = 6 grid.
file(READ ${CMAKE_SOURCE_DIR}/scenes/campaign/H6.toml CHUTE_DEMO_short_run_grid)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_SOURCE_DIR}/scenes/campaign/H6.toml)
file(WRITE ${CMAKE_BINARY_DIR}/generated/demo_scene_text.hpp.in
     "#pragma once\nnamespace chute::cli {\ninline constexpr const char* kDemoGridText = R\"chute_demo(@CHUTE_DEMO_grid@)chute_demo\";\ninline constexpr const char* kDemoBaseSceneText = R\"chute_demo(@CHUTE_DEMO_base@)chute_demo\";\ninline constexpr const char* kShortRunGridText = R\"chute_demo(@CHUTE_DEMO_short_run_grid@)chute_demo\";\n}\n")
configure_file(${CMAKE_BINARY_DIR}/generated/demo_scene_text.hpp.in
               ${CMAKE_BINARY_DIR}/generated/demo_scene_text.hpp @ONLY)
target_compile_definitions(chute PRIVATE CHUTE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# The bench driver (bench/lammps_compare.sh); benchmarks are not tests.
add_subdirectory(bench)

if(CHUTE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# `cmake --install build --prefix DIR`: the executable alone (scenes and the default scene are
# compiled in), so a long campaign runs from a copy that rebuilding the work tree never touches.
install(TARGETS chute RUNTIME DESTINATION bin)
