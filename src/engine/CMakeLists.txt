# seedsim_engine: world, integrator, walls, prescribed motion, and the Bullet glue (compiled
# from callbacks/bullet_glue.cpp: the only translation unit of the engine that sees Bullet).
add_library(seedsim_engine STATIC
  motion.cpp
  walls.cpp
  world.cpp
  checkpoint.cpp
  contacts.cpp
  settle_case.cpp
  stability.cpp
  ${PROJECT_SOURCE_DIR}/callbacks/bullet_glue.cpp)
target_include_directories(seedsim_engine PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/callbacks)
target_link_libraries(seedsim_engine PUBLIC seedsim_laws seedsim_common Eigen3::Eigen
  PRIVATE seedsim_bullet seedsim_options)
# Threads for the force loop and integration (GCC's OpenMP runtime, part of the compiler).
find_package(OpenMP)
if(OpenMP_CXX_FOUND)
  target_link_libraries(seedsim_engine PUBLIC OpenMP::OpenMP_CXX)
  target_compile_definitions(seedsim_engine PRIVATE SEEDSIM_OPENMP)
endif()

# seedsim_output: a World's run to HDF5/XDMF through seedsim_io.
add_library(seedsim_output STATIC output.cpp)
target_link_libraries(seedsim_output PUBLIC seedsim_engine seedsim_io
  PRIVATE nlohmann_json::nlohmann_json seedsim_options)
