find_package(Catch2 2.13 REQUIRED)
include(Catch)

# One Catch2 executable per part; each test file is picked up by the glob, so adding a test is
# adding a file. Shared Catch main in tests/catch_main.cpp.
add_library(chute_catch_main OBJECT catch_main.cpp)
target_link_libraries(chute_catch_main PUBLIC Catch2::Catch2 GSL::gsl)

foreach(part dem calibration continuum)
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/*.cpp)
  if(_src)
    add_executable(test_${part} ${_src} $<TARGET_OBJECTS:chute_catch_main>)
    target_link_libraries(test_${part} PRIVATE chute_${part} Catch2::Catch2 GSL::gsl)
    target_compile_definitions(test_${part} PRIVATE
      CHUTE_SOURCE_DIR="${CMAKE_SOURCE_DIR}" CHUTE_BINARY="$<TARGET_FILE:chute>")
    if(part STREQUAL "dem") # white-box tests of the engine's private parts (threads, force loop)
      target_include_directories(test_dem PRIVATE ${CMAKE_SOURCE_DIR}/dem/src)
    endif()
    catch_discover_tests(test_${part} TEST_PREFIX "${part}: " PROPERTIES LABELS ${part})
  endif()
endforeach()

# Script-level tests (CLI, notebooks, MPI) register themselves here.
file(GLOB _cmake_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${_cmake_tests})
  include(${f})
endforeach()
