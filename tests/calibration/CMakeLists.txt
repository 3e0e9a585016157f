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

# Sweeps and calibrate (src/sweep). They start executables (identity_model, the scenarios),
# so they are built first; label scenario: seconds, not milliseconds, and not the unit tier
# the sanitizer job rebuilds.
if(TARGET seedsim_sweep)
  set(_sweep_defs
    SEEDSIM_SWEEP_EXE="$<TARGET_FILE:sweep>"
    SEEDSIM_CALIBRATE_EXE="$<TARGET_FILE:calibrate>"
    SEEDSIM_IDENTITY_EXE="$<TARGET_FILE:identity_model>"
    SEEDSIM_TEST_SCRATCH="${CMAKE_CURRENT_BINARY_DIR}/scratch")
  seedsim_add_test(calibration_sweep LABEL scenario
    SOURCES test_sweep.cpp LIBS seedsim_sweep)
  seedsim_add_test(calibration_calibrate LABEL scenario
    SOURCES test_calibrate.cpp LIBS seedsim_sweep seedsim_calibration nlohmann_json::nlohmann_json)
  target_compile_definitions(calibration_sweep PRIVATE ${_sweep_defs})
  target_compile_definitions(calibration_calibrate PRIVATE ${_sweep_defs})
  if(TARGET repose AND TARGET slide)  # the DEM test of calibrate
    target_compile_definitions(calibration_calibrate PRIVATE
      SEEDSIM_REPOSE_EXE_DEFAULT="$<TARGET_FILE:repose>")
    add_dependencies(calibration_calibrate repose slide)
  endif()
  add_dependencies(calibration_sweep sweep identity_model)
  add_dependencies(calibration_calibrate calibrate identity_model)
  set(_sweep_tests calibration_sweep calibration_calibrate)
  # mpirun -np 2 against a local run: only where MPI was found (CI installs it and checks that
  # this test exists, .ci/run).
  if(SEEDSIM_MPIEXEC)
    seedsim_add_test(calibration_sweep_mpi LABEL scenario
      SOURCES test_sweep_mpi.cpp LIBS seedsim_sweep)
    target_compile_definitions(calibration_sweep_mpi PRIVATE ${_sweep_defs}
      SEEDSIM_MPIEXEC="${SEEDSIM_MPIEXEC}")
    add_dependencies(calibration_sweep_mpi sweep identity_model)
    list(APPEND _sweep_tests calibration_sweep_mpi)
  endif()
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    foreach(_t IN ITEMS ${_sweep_tests})
      target_compile_options(${_t} PRIVATE -Wno-restrict)
    endforeach()
  endif()
endif()
