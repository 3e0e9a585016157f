# Robustness (issue 8). unit: every reader against bad input (decimal comma, byte-order mark,
# CRLF, unknown units, NaN/inf, duplicate keys, impossible parameters), milliseconds each.
# physics: instability detection with Bullet in the loop, seconds. The fuzz targets are in
# tests/fuzz (clang only, built by .ci/run in its own build directory).
seedsim_add_test(robustness_inputs LABEL unit SOURCES test_inputs.cpp
  LIBS seedsim_scenario seedsim_shapes seedsim_calibration seedsim_diagnosis)
