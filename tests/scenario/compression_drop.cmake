# Scenario tier, compression and drop (and the common infrastructure they share). Runs the ci
# presets in-process; the soil bed is cached in the build tree, shared by the tests.
set(_scen_cache ${CMAKE_BINARY_DIR}/scenario-test-cache)
if(TARGET seedsim_scenario)
  seedsim_add_test(test_scenario_common LABEL scenario
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_scenario_common.cpp
    LIBS seedsim_scenario tomlplusplus::tomlplusplus)
  target_compile_definitions(test_scenario_common PRIVATE SCEN_TEST_CACHE="${_scen_cache}")
endif()
if(TARGET seedsim_compression)
  seedsim_add_test(test_compression LABEL scenario
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_compression.cpp
    LIBS seedsim_compression seedsim_io)
  target_compile_definitions(test_compression PRIVATE SCEN_TEST_CACHE="${_scen_cache}"
    COMPRESSION_EXE="$<TARGET_FILE:compression>")
  add_dependencies(test_compression compression)
endif()
if(TARGET seedsim_drop)
  seedsim_add_test(test_drop LABEL scenario
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_drop.cpp
    LIBS seedsim_drop seedsim_io)
  target_compile_definitions(test_drop PRIVATE SCEN_TEST_CACHE="${_scen_cache}"
    DROP_EXE="$<TARGET_FILE:drop>")
  add_dependencies(test_drop drop)
endif()
