set(SEEDSIM_CALIBRATION_TESTS calibration_paper_tables calibration_designs calibration_design_csv
  calibration_optimise calibration_plots)
seedsim_add_test(calibration_paper_tables LABEL unit
  SOURCES test_paper_tables.cpp LIBS seedsim_calibration)
seedsim_add_test(calibration_designs LABEL unit
  SOURCES test_designs.cpp LIBS seedsim_calibration)
seedsim_add_test(calibration_design_csv LABEL unit
  SOURCES test_design_csv.cpp LIBS seedsim_calibration)
seedsim_add_test(calibration_optimise LABEL unit
  SOURCES test_optimise.cpp LIBS seedsim_calibration)
seedsim_add_test(calibration_plots LABEL unit
  SOURCES test_plots.cpp LIBS seedsim_calibration)

# GCC 12 false -Wrestrict in libstdc++'s string operator+ (GCC bug 105329); see
# src/calibration/CMakeLists.txt.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  foreach(_t IN ITEMS ${SEEDSIM_CALIBRATION_TESTS})
    target_compile_options(${_t} PRIVATE -Wno-restrict)
  endforeach()
endif()
