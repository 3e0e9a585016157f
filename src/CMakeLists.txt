# Header-only pieces every library shares (error types).
add_library(seedsim_common INTERFACE)
target_include_directories(seedsim_common INTERFACE ${PROJECT_SOURCE_DIR}/src)

foreach(_sub io engine calibration bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_sub}/CMakeLists.txt AND NOT _sub IN_LIST SEEDSIM_SKIP)
    add_subdirectory(${_sub})
  endif()
endforeach()
if(NOT "diagnosis" IN_LIST SEEDSIM_SKIP)
  add_subdirectory(diagnosis)  # issue 6: diagnose and synthesize
endif()
