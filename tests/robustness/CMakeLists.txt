# Robustness (issue 8). unit: every reader against bad input (decimal comma, byte-order mark,
# CRLF, unknown units, NaN/inf, duplicate keys, impossible parameters), milliseconds each.
# physics: instability detection with Bullet in the loop, seconds. The fuzz targets are in
# tests/fuzz (clang only, built by .ci/run in its own build directory).
seedsim_add_test(robustness_inputs LABEL unit SOURCES test_inputs.cpp
  LIBS seedsim_scenario seedsim_shapes seedsim_calibration seedsim_diagnosis)
seedsim_add_test(robustness_stability LABEL physics SOURCES test_stability.cpp
  LIBS seedsim_engine)
seedsim_add_test(robustness_resources LABEL unit SOURCES test_resources.cpp
  LIBS seedsim_scenario)
# A scenario given an --out it cannot write stops before it prepares its soil bed, naming the
# directory (the first line of its output; it takes well under a second).
if(TARGET drop)
  add_test(NAME robustness_out_under_a_file
    COMMAND drop --out ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt/out --quiet)
  set_tests_properties(robustness_out_under_a_file PROPERTIES LABELS scenario TIMEOUT 30
    PASS_REGULAR_EXPRESSION "CMakeLists.txt/out: cannot create the output directory")
endif()
