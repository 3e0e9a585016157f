# seedsim_sweep: runs a scenario at every point of a design, in parallel child processes on
# this machine and on other MPI ranks, results in one HDF5 file (README in src/calibration).
add_library(seedsim_sweep STATIC
  executor.cpp
  identity.cpp
  mpi.cpp
  runner.cpp
  scenarios.cpp
  sweep.cpp
  sweep_file.cpp)
target_include_directories(seedsim_sweep PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(seedsim_sweep
  PUBLIC seedsim_common Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE seedsim_options seedsim_hdf5)

# MPI: optional at configure time only because a machine may lack it; CI installs
# libopenmpi-dev and checks that the MPI test exists (.ci/run).
find_package(MPI COMPONENTS C)
if(MPI_C_FOUND)
  target_compile_definitions(seedsim_sweep PRIVATE SEEDSIM_HAVE_MPI)
  target_link_libraries(seedsim_sweep PRIVATE MPI::MPI_C)
  set(SEEDSIM_MPIEXEC "${MPIEXEC_EXECUTABLE}" CACHE INTERNAL "mpirun for the sweep tests")
else()
  message(WARNING "MPI not found: sweep and calibrate are built without MPI "
                  "(apt-get install libopenmpi-dev openmpi-bin)")
  set(SEEDSIM_MPIEXEC "" CACHE INTERNAL "mpirun for the sweep tests")
endif()
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(seedsim_sweep PRIVATE -Wno-restrict)
endif()

add_executable(sweep tools/sweep.cpp)
target_link_libraries(sweep PRIVATE seedsim_sweep seedsim_calibration seedsim_options
  CLI11::CLI11)

add_executable(calibrate tools/calibrate.cpp calibrate_workflow.cpp
  ${PROJECT_SOURCE_DIR}/src/calibration/tools/tool_common.cpp)
target_link_libraries(calibrate PRIVATE seedsim_sweep seedsim_calibration seedsim_options
  CLI11::CLI11)

# The identity model needs the scenarios' config reader (scenarios/common).
add_executable(identity_model tools/identity_model.cpp)
target_link_libraries(identity_model PRIVATE seedsim_sweep seedsim_scenario seedsim_options
  CLI11::CLI11)
foreach(_t sweep calibrate identity_model)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${_t} PRIVATE -Wno-restrict)
  endif()
endforeach()

# The table of scenario executables (scenarios.cpp). Deferred to the end of the top-level
# directory: the scenarios are added after src/, and only existing targets go in.
function(seedsim_sweep_scenario_table)
  set(_table "identity=$<TARGET_FILE:identity_model>")
  foreach(_s compression drop slide repose settle)
    if(TARGET ${_s})
      string(APPEND _table "|${_s}=$<TARGET_FILE:${_s}>")
      add_dependencies(calibrate ${_s})
    endif()
  endforeach()
  add_dependencies(calibrate identity_model)
  add_dependencies(sweep identity_model)
  set_property(SOURCE ${PROJECT_SOURCE_DIR}/src/sweep/scenarios.cpp TARGET_DIRECTORY seedsim_sweep
    APPEND PROPERTY COMPILE_DEFINITIONS "SEEDSIM_SCENARIO_EXES=\"${_table}\"")
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL seedsim_sweep_scenario_table)
