# Design of experiments and response-surface statistics (issue 5, statistics half).
add_library(seedsim_calibration STATIC
  design.cpp
  design_csv.cpp
  model.cpp
  optimise.cpp
  plots.cpp
  report.cpp
  stats.cpp)
target_include_directories(seedsim_calibration PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(seedsim_calibration
  PUBLIC seedsim_common Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE seedsim_options Boost::headers NLopt::nlopt PkgConfig::CAIRO)
# GCC 12 reports a false -Wrestrict inside libstdc++'s operator+ on strings at -O2 (GCC bug
# 105329, fixed in GCC 13), which -Werror turns into a failed build of correct code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(seedsim_calibration PRIVATE -Wno-restrict)
endif()

add_executable(doe tools/doe.cpp tools/tool_common.cpp)
target_link_libraries(doe PRIVATE seedsim_calibration seedsim_options CLI11::CLI11)

add_executable(analyze tools/analyze.cpp tools/tool_common.cpp)
target_link_libraries(analyze PRIVATE seedsim_calibration seedsim_options CLI11::CLI11)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(doe PRIVATE -Wno-restrict)
  target_compile_options(analyze PRIVATE -Wno-restrict)
endif()

# The sweep runner and the calibrate workflow (src/sweep) sit on top of this library and of the
# scenarios; added from here so src/CMakeLists.txt stays as it is.
if(NOT "sweep" IN_LIST SEEDSIM_SKIP)
  add_subdirectory(${PROJECT_SOURCE_DIR}/src/sweep ${PROJECT_BINARY_DIR}/src/sweep)
endif()
