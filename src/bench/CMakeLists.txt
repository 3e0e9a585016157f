add_executable(bench bench.cpp)
target_link_libraries(bench PRIVATE seedsim_engine CLI11::CLI11 nlohmann_json::nlohmann_json seedsim_options)
# Where bench finds the LIGGGHTS input script of case (e) (liggghts/settle.in).
target_compile_definitions(bench PRIVATE SEEDSIM_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
find_package(OpenMP)
if(OpenMP_CXX_FOUND)
  target_link_libraries(bench PRIVATE OpenMP::OpenMP_CXX)
endif()
