# Three tiers, selected by label:
#   unit     - contact laws, statistics, parsers: no Bullet, milliseconds each (ctest -L unit)
#   physics  - analytic physics with Bullet in the loop: seconds each (ctest -L physics)
#   scenario - small scenario regressions and determinism (ctest -L scenario)
find_package(GTest REQUIRED)
include(GoogleTest)

# seedsim_add_test(<name> LABEL <unit|physics|scenario> SOURCES ... LIBS ...)
function(seedsim_add_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main seedsim_options)
  gtest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL}
    DISCOVERY_TIMEOUT 120 WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endfunction()

foreach(_sub unit physics io shapes calibration scenario)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_sub}/CMakeLists.txt AND NOT _sub IN_LIST SEEDSIM_SKIP)
    add_subdirectory(${_sub})
  endif()
endforeach()
add_subdirectory(robustness)  # issue 8: readers against bad input, instability detection
if(NOT "diagnosis" IN_LIST SEEDSIM_SKIP)
  add_subdirectory(diagnosis)  # issue 6: diagnosis (reader, statistics, reduced-model twins)
endif()
