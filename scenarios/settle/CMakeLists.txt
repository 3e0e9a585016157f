add_executable(settle settle.cpp)
target_link_libraries(settle PRIVATE seedsim_output seedsim_io CLI11::CLI11 nlohmann_json::nlohmann_json seedsim_options)
