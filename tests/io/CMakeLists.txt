seedsim_add_test(io_trajectory_test LABEL unit
  SOURCES trajectory_test.cpp test_frames.cpp
  LIBS seedsim_io seedsim_hdf5)
