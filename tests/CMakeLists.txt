find_package(Catch2 2.13 REQUIRED)
include(Catch)

# One Catch2 executable per part; each test file is picked up by the glob, so adding a test is
# adding a file. Shared Catch main in tests/catch_main.cpp.
add_library(chute_catch_main OBJECT catch_main.cpp)
target_link_libraries(chute_catch_main PUBLIC Catch2::Catch2 GSL::gsl)

# The sanitizer stage (.ci/sanitize) builds only the test files that hold [sanitize] cases.
option(CHUTE_SANITIZE_SUBSET "Build only the test files with [sanitize] test cases" OFF)

foreach(part dem calibration continuum)
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/*.cpp)
  if(CHUTE_SANITIZE_SUBSET)
    set(_tagged_src)
    foreach(_f ${_src})
      file(STRINGS ${_f} _tagged REGEX "\\[sanitize\\]" LIMIT_COUNT 1)
      if(_tagged)
        list(APPEND _tagged_src ${_f})
      endif()
    endforeach()
    set(_src ${_tagged_src})
  endif()
  if(_src)
    add_executable(test_${part} ${_src} $<TARGET_OBJECTS:chute_catch_main>)
    target_link_libraries(test_${part} PRIVATE chute_${part} Catch2::Catch2 GSL::gsl)
    target_compile_definitions(test_${part} PRIVATE
      CHUTE_SOURCE_DIR="${CMAKE_SOURCE_DIR}" CHUTE_BINARY="$<TARGET_FILE:chute>")
    if(part STREQUAL "calibration") # the calibration file written here, read by the model
      target_link_libraries(test_calibration PRIVATE chute_continuum)
    endif()
    if(part STREQUAL "dem") # white-box tests of the engine's private parts (threads, force loop)
      target_include_directories(test_dem PRIVATE ${CMAKE_SOURCE_DIR}/dem/src)
    endif()
    # Test cases tagged [sanitize] (fast ones that exercise the readers and small runs) also get
    # the ctest label `sanitize`: .ci/run runs them again in an AddressSanitizer and
    # UndefinedBehaviorSanitizer build (ctest -L sanitize). Two discoveries, one test each.
    catch_discover_tests(test_${part} TEST_PREFIX "${part}: " TEST_SPEC "~[sanitize]~[.]"
                         PROPERTIES LABELS ${part})
    catch_discover_tests(test_${part} TEST_PREFIX "${part}: " TEST_SPEC "[sanitize]"
                         TEST_LIST test_${part}_sanitize_tests)
    set(_labels ${CMAKE_CURRENT_BINARY_DIR}/test_${part}_sanitize_labels.cmake)
    file(WRITE ${_labels} "if(test_${part}_sanitize_tests)\n  set_tests_properties("
         "\${test_${part}_sanitize_tests} PROPERTIES LABELS \"${part}\;sanitize\")\nendif()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${_labels})
  endif()
endforeach()

# Script-level tests (CLI, notebooks, MPI) register themselves here.
file(GLOB _cmake_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${_cmake_tests})
  include(${f})
endforeach()
