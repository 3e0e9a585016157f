# seedsim_scenario: what every experiment scenario shares (config + presets + overrides,
# parameter sets and the contact switch, soil bed + cache, clumps as bodies, recording sets,
# JSON summary, progress and the step loop). See scenarios/README.md.
add_library(seedsim_scenario STATIC
  bed.cpp
  cli.cpp
  clump_body.cpp
  config.cpp
  contact_force.cpp
  params.cpp
  recording.cpp
  resources.cpp
  run.cpp)
target_include_directories(seedsim_scenario PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(seedsim_scenario
  PUBLIC seedsim_output seedsim_engine seedsim_io seedsim_shapes CLI11::CLI11
         nlohmann_json::nlohmann_json
  PRIVATE seedsim_recording seedsim_options tomlplusplus::tomlplusplus)
# SEEDSIM_SOURCE_DIR / SEEDSIM_VERSION are used in the library's sources only.
# GCC 12 reports a false -Wrestrict inside std::string's operator+ once InputError::format
# (src/common/error.h) is inlined at -O2 (GCC bug 105651), as in src/io.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(seedsim_scenario PUBLIC -Wno-restrict)
endif()
