# compare: runs scenario executables under the three contact modes, writes a table and a figure.
add_executable(compare compare.cpp)
target_link_libraries(compare PRIVATE seedsim_io CLI11::CLI11 nlohmann_json::nlohmann_json
  seedsim_options)
