set(SEEDSIM_CALIBRATION_TESTS calibration_paper_tables)
seedsim_add_test(calibration_paper_tables LABEL unit
  SOURCES test_paper_tables.cpp LIBS seedsim_calibration)

# GCC 12 false -Wrestrict in libstdc++'s string operator+ (GCC bug 105329); see
# src/calibration/CMakeLists.txt.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  foreach(_t IN ITEMS ${SEEDSIM_CALIBRATION_TESTS})
    target_compile_options(${_t} PRIVATE -Wno-restrict)
  endforeach()
endif()
