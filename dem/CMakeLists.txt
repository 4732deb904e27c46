file(GLOB CHUTE_DEM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(chute_dem ${CHUTE_DEM_SOURCES})
target_include_directories(chute_dem PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The engine never reads errno: without it std::sqrt is the bare (correctly rounded) instruction,
# with no check-and-call fallback in the force loop. Results are bit for bit the same.
target_compile_options(chute_dem PRIVATE -fno-math-errno)
# No CLI11 and no process control here: the command line and signals are the executable's
# (apps/, chute_cli, chute_process).
target_link_libraries(chute_dem PUBLIC chute_common OpenMP::OpenMP_CXX tomlplusplus::tomlplusplus
                                       hdf5::hdf5)
file(GLOB _cli CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/*_commands.cpp)
set(CHUTE_CLI_SOURCES ${CHUTE_CLI_SOURCES} ${_cli} PARENT_SCOPE)

# The command-line layer: the subcommand registry (chute/cli/registry.hpp) that every part's
# apps/*_commands.cpp includes. Only the executable links it; no library sees CLI11.
add_library(chute_cli INTERFACE)
target_include_directories(chute_cli INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/apps/include)
target_link_libraries(chute_cli INTERFACE chute_common CLI11::CLI11)

# The run-file layer: the HDF5 wrapper (chute/dem/io/h5.hpp), the summary format and the
# cross-section fields reader (chute/runfile/fields.hpp). HDF5 only, no engine, so calibration
# and compare can read runs.
add_library(chute_runfile runfile/h5.cpp runfile/summary.cpp runfile/fields.cpp)
target_include_directories(chute_runfile PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/runfile/include)
target_link_libraries(chute_runfile PUBLIC chute_common hdf5::hdf5)
target_link_libraries(chute_dem PUBLIC chute_runfile)

# The embedded default scene is scenes/default.toml, compiled in (one source of truth).
file(READ ${CMAKE_SOURCE_DIR}/scenes/default.toml CHUTE_DEFAULT_SCENE)
file(WRITE ${CMAKE_BINARY_DIR}/generated/default_scene_text.hpp.in
     "#pragma once\nnamespace chute::dem {\ninline constexpr const char* kDefaultSceneText = R\"chute_scene(@CHUTE_DEFAULT_SCENE@)chute_scene\";\n}\n")
configure_file(${CMAKE_BINARY_DIR}/generated/default_scene_text.hpp.in
               ${CMAKE_BINARY_DIR}/generated/default_scene_text.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/scenes/default.toml)

# Process control: child processes (posix_spawn, waitpid) and SIGINT/SIGTERM as a stop
# request. Used by the sweep and the executable; never by the engine.
add_library(chute_process process/child.cpp process/stop_signals.cpp)
target_include_directories(chute_process PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/process/include)

# Parameter sweeps (`chute sweep`): a local pool of child runs, or MPI ranks when MPI was found.
file(GLOB CHUTE_SWEEP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sweep/*.cpp)
add_library(chute_sweep ${CHUTE_SWEEP_SOURCES})
target_include_directories(chute_sweep PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/sweep/include)
target_link_libraries(chute_sweep PUBLIC chute_dem chute_runfile chute_process chute_common)
if(MPI_CXX_FOUND)
  target_link_libraries(chute_sweep PUBLIC MPI::MPI_CXX)
  target_compile_definitions(chute_sweep PUBLIC CHUTE_HAVE_MPI)
endif()
