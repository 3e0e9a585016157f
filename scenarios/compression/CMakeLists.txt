# compression: the texture-analyser scenario (library for tests + executable).
add_library(seedsim_compression STATIC compression.cpp)
target_include_directories(seedsim_compression PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(seedsim_compression PUBLIC seedsim_scenario PRIVATE seedsim_options)
add_executable(compression main.cpp)
target_link_libraries(compression PRIVATE seedsim_compression seedsim_options)
