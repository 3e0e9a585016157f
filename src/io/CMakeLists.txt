# seedsim_io: HDF5 trajectories (+ XDMF for ParaView), PNG plots (cairo), CSV tables.
# HDF5 and cairo stay PRIVATE: no public header includes them.
add_library(seedsim_io STATIC
  hdf5_util.cpp
  h5_column.cpp
  xdmf.cpp
  trajectory_writer.cpp
  trajectory_reader.cpp
  contact_columns.cpp
  plot.cpp
  csv.cpp
)
target_link_libraries(seedsim_io
  PUBLIC seedsim_common Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE seedsim_options seedsim_hdf5 PkgConfig::CAIRO)
# GCC 12 reports a false -Wrestrict inside std::string's operator+ once InputError::format
# (src/common/error.h) is inlined at -O2 (GCC bug 105651); it is not a bug in our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(seedsim_io PRIVATE -Wno-restrict)
endif()
