# The bench driver (bench/lammps_compare.sh). Not part of the chute CLI: it uses the engine's
# private force-loop interface (dem/src/force_loop.hpp) to time the hot loop alone.
# Enabled by `add_subdirectory(bench)` in the top-level CMakeLists.txt; without it the script
# compiles the driver itself with g++ against the built chute_dem.
add_executable(chute_bench chute_bench.cpp)
target_include_directories(chute_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../dem/src)
target_link_libraries(chute_bench PRIVATE chute_dem)
# What streaming the engine's state costs on this machine, the floor under flat throughput.
add_executable(chute_memory_stream memory_stream.cpp)
# Each diagnostic's cost against none on a flowing state (bench/diag_cost.sh).
add_executable(chute_diag_cost diag_cost.cpp)
target_link_libraries(chute_diag_cost PRIVATE chute_dem)
