add_executable(bench bench.cpp)
target_link_libraries(bench PRIVATE seedsim_engine CLI11::CLI11 nlohmann_json::nlohmann_json seedsim_options)
