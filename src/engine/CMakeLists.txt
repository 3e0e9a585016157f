# seedsim_engine: world, integrator, walls, prescribed motion, and the Bullet glue (compiled
# from callbacks/bullet_glue.cpp: the only translation unit of the engine that sees Bullet).
add_library(seedsim_engine STATIC
  motion.cpp
  walls.cpp
  world.cpp
  checkpoint.cpp
  settle_case.cpp
  ${PROJECT_SOURCE_DIR}/callbacks/bullet_glue.cpp)
target_include_directories(seedsim_engine PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/callbacks)
target_link_libraries(seedsim_engine PUBLIC seedsim_laws seedsim_common Eigen3::Eigen
  PRIVATE seedsim_bullet seedsim_options)

# seedsim_output: a World's run to HDF5/XDMF through seedsim_io.
add_library(seedsim_output STATIC output.cpp)
target_link_libraries(seedsim_output PUBLIC seedsim_engine seedsim_io
  PRIVATE nlohmann_json::nlohmann_json seedsim_options)
