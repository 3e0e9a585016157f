# seedsim_repose: angle of repose from a side image (also a photograph) and from particle
# positions, and the side-view renderer. No engine dependency: the unit tests need none.
add_library(seedsim_repose STATIC repose_measure.cpp)
target_include_directories(seedsim_repose PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(seedsim_repose PUBLIC seedsim_common Eigen3::Eigen
  PRIVATE PkgConfig::CAIRO seedsim_options)

# The scenario (needs the common scenario infrastructure).
if(TARGET seedsim_scenario)
  add_library(seedsim_repose_case STATIC repose_case.cpp pile_csv.cpp)
  target_link_libraries(seedsim_repose_case PUBLIC seedsim_repose seedsim_scenario
    PRIVATE seedsim_options)
  add_executable(repose repose.cpp)
  target_link_libraries(repose PRIVATE seedsim_repose_case seedsim_options)
endif()
