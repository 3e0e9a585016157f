seedsim_add_test(io_trajectory_test LABEL unit
  SOURCES trajectory_test.cpp test_frames.cpp
  LIBS seedsim_io seedsim_hdf5)
seedsim_add_test(io_plot_csv_test LABEL unit
  SOURCES plot_csv_test.cpp test_frames.cpp
  LIBS seedsim_io)
