# Scenario tier (LABEL scenario): small presets with stored reference values, determinism.
# Each part is owned by the scenario it tests; both are optional while they are written.
include(${CMAKE_CURRENT_SOURCE_DIR}/compression_drop.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/slide_repose.cmake OPTIONAL)
