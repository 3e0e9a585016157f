# drop: a seed bouncing on the soil bed (library for tests + executable).
add_library(seedsim_drop STATIC drop.cpp)
target_include_directories(seedsim_drop PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(seedsim_drop PUBLIC seedsim_scenario PRIVATE seedsim_options)
add_executable(drop main.cpp)
target_link_libraries(drop PRIVATE seedsim_drop seedsim_options)
